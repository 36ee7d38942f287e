"""A parameter a file gives as text, through its A2L's verbal table.

INCA and ASCET write a parameter whose COMPU_METHOD is TAB_VERB (a boolean, an enum: COMPU_VTAB "false"/"true",
"off"/"on") as its text: ``FESTWERT flag TEXT "true"``. The ECU stores the code the table gives that text, so a
file's text is that code; a text the table does not hold, or a parameter with no table, is one line.
"""

from __future__ import annotations

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l.cal import A2lCharacteristic

TEXTS_NAMED = 6  # texts a refusal lists before it counts the rest


def value_of_text(c: A2lCharacteristic, text: str, origin: str) -> np.ndarray:
    """The code ``c``'s verbal table gives ``text`` (a range's low end), as the parameter's value."""
    table = c.verbal_texts
    for low, _, name in table:
        if name == text:
            return np.array(low)
    if not table:
        raise BadInputError(f"{origin}: {c.name} is given as text ({text!r}), and its A2L conversion gives no texts "
                            f"(no COMPU_VTAB): give its number")
    listed = ", ".join(repr(name) for _, _, name in table[:TEXTS_NAMED]) + (
        f" and {len(table) - TEXTS_NAMED} more" if len(table) > TEXTS_NAMED else "")
    raise BadInputError(f"{origin}: {c.name} is given as text ({text!r}), which its COMPU_VTAB does not hold "
                        f"(it holds {listed}): nothing written")
