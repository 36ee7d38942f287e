"""The calibration segments and pages as the A2L declares them: each MEMORY_SEGMENT's ``IF_DATA XCP SEGMENT`` with its
``PAGE`` blocks (ASAM MCD-1 XCP part 2, the standard AML's ``struct Segment``).

Which page is the working page is not fixed by XCP: XCPlite's page 0 is writable and its page 1 is
the read-only reference, the simulated ECU's are the other way round. A page XCP may write
(``XCP_WRITE_ACCESS_*`` other than ``NOT_ALLOWED``) is a working page, one it may not write is the
reference page, per segment. An A2L without these blocks names no page: its pages are numbers only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

READ_ONLY = "XCP_WRITE_ACCESS_NOT_ALLOWED"
ROLES = ("working", "reference")


@dataclass(frozen=True)
class Segment:
    """One calibration segment: its XCP number and, per page number, whether XCP may write it."""

    name: str
    number: int
    address: int
    size: int
    writable: dict[int, bool] = field(default_factory=dict)
    checksum_block: int | None = None  # the SEGMENT's CHECKSUM MAX_BLOCK_SIZE: BUILD_CHECKSUM over at most this

    def page(self, role: str) -> int | None:
        """The page number of ``role`` ("working" or "reference"); None when the A2L declares none."""
        return next((n for n, w in sorted(self.writable.items()) if w == (role == "working")), None)

    def role(self, page: int) -> str:
        """What ``page`` is: "working", "reference", or "page N" when the A2L does not say."""
        if page not in self.writable:
            return f"page {page}"
        return "working" if self.writable[page] else "reference"

    @property
    def single_page(self) -> int | None:
        """The page of a segment that declares only one (XCPlite's OPTION_CAL_SEGMENTS_SINGLE_PAGE): ECU and XCP
        are always on it, and such a slave answers no GET_CAL_PAGE (ERR_CMD_UNKNOWN); None for two or more."""
        return next(iter(self.writable)) if len(self.writable) == 1 else None

    def contains(self, address: int, size: int) -> bool:
        return self.address <= address and address + size <= self.address + self.size


def declared_segments(a2l: Any) -> list[Segment]:
    """``segments(a2l)``, read once per loaded A2L (kept on it)."""
    found = getattr(a2l, "_calibration_segments", None)
    if found is None:
        found = segments(a2l)
        setattr(a2l, "_calibration_segments", found)
    return found


def segments(a2l: Any) -> list[Segment]:
    """Every MEMORY_SEGMENT with an ``IF_DATA XCP SEGMENT`` block, in A2L order: the IF_DATA as the cache
    holds it parsed (``A2lDatabase.segment_if_data``), so that calibrating never imports pya2l."""
    found = []
    for name, address, size in a2l.db.execute("SELECT name, address, size FROM memory_segment ORDER BY rid"):
        for parsed in a2l.segment_if_data.get(name) or []:
            for block in (parsed or {}).get("XCP", []) if isinstance(parsed, dict) else []:
                if isinstance(block, dict) and "SEGMENT" in block:
                    found.append(_segment(str(name), int(address), int(size), block["SEGMENT"]))
    return found


def _segment(name: str, address: int, size: int, fields: list[Any]) -> Segment:
    tags = next((f for f in fields if isinstance(f, dict)), {})
    pages = tags.get("PAGE") or []
    if pages and not isinstance(pages[0], list):  # one PAGE block comes unwrapped
        pages = [pages]
    writable = {int(p[0]): p[3] != READ_ONLY for p in pages if len(p) >= 4}
    checksum = tags.get("CHECKSUM") or []
    limits = next((f for f in checksum if isinstance(f, dict)), {}) if isinstance(checksum, list) else {}
    block = limits.get("MAX_BLOCK_SIZE")
    return Segment(name, int(fields[0]), address, size, writable, int(block) if block else None)


def segment_of(found: list[Segment], address: int, size: int) -> Segment | None:
    """The declared segment that holds ``size`` bytes at ``address``."""
    return next((s for s in found if s.contains(address, size)), None)
