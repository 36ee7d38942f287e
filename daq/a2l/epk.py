"""The A2L's EPK: the version string of the data it describes (MOD_PAR ``EPK "..."``) and where the ECU and
its images hold it (``ADDR_EPK``). An image or an ECU whose bytes there differ is of another version.

Plain SQL on pya2ldb's database, as the rest of the calibration layer reads it (no pya2l import).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Epk:
    identifier: str
    address: int

    @property
    def size(self) -> int:
        return len(self.identifier.encode("latin-1", errors="replace"))


def a2l_epk(a2l: Any) -> Epk | None:
    """The module's EPK and its first ADDR_EPK; None when the A2L declares either not."""
    db = a2l.db
    identifier = db.execute("SELECT identifier FROM epk ORDER BY rid").fetchone()
    address = db.execute("SELECT address FROM addr_epk ORDER BY rid").fetchone()
    if identifier is None or address is None or not identifier[0]:
        return None
    return Epk(str(identifier[0]), int(address[0]))
