"""The EPK check: the A2L's version string (``daq/a2l/epk.py``) against the bytes an image and the ECU hold
at its address. A dataset of another version put on an ECU (or read with another A2L) lands on the wrong
addresses, so a mismatch is refused in one line naming all three, unless ``--force`` (then it is said).
"""

from __future__ import annotations

import sys
from typing import Any

from coldphase.errors import BadInputError, UserError
from daq.a2l.epk import Epk, a2l_epk


def held_epk(memory: Any, epk: Epk) -> str | None:
    """The text at the EPK's address (NULs dropped); None where the image has no bytes or the ECU refuses."""
    try:
        raw = memory.read_bytes(epk.address, 0, epk.size)
    except UserError:
        return None
    return raw.rstrip(b"\0").decode("latin-1")


def check_epk(a2l: Any, memories: list[Any], *, force: bool, quiet: bool = False) -> None:
    """Each memory (an image, the ECU) must hold the A2L's EPK; an A2L without one is not checked."""
    epk = a2l_epk(a2l)
    if epk is None:
        return
    held = [(m.describe(), held_epk(m, epk)) for m in memories]
    if all(text == epk.identifier for _, text in held):
        return
    values = ", ".join(f"{where} holds " + (repr(text) if text is not None else "none") for where, text in held)
    line = (f"EPK mismatch at 0x{epk.address:08X}: {a2l.path.name} says {epk.identifier!r}, {values}")
    if not force:
        raise BadInputError(f"{line}: refused (give --force to go on anyway)")
    if not quiet:
        print(f"{line}: going on (--force)", file=sys.stderr)
