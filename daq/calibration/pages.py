"""The pages an ECU and XCP are on, named by the roles the A2L declares (``daq/a2l/segments.py``).

Which page is the working page is not fixed by XCP: each segment's ``PAGE`` blocks say it, so a
page switch asks for a role ("working", "reference") and reports the numbers it found per segment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from coldphase.errors import BadInputError
from daq.a2l.segments import ROLES, Segment, declared_segments

MODE_ECU, MODE_XCP = 0x01, 0x02  # GET_CAL_PAGE's modes: the page the ECU runs on, the one XCP accesses


def pages_for(a2l: Any, role: str) -> list[tuple[Segment, int]]:
    """(segment, page number) of ``role`` for every declared segment; an A2L that declares no pages, or a
    segment without such a page, is the user's one-line error (nothing is switched)."""
    found = declared_segments(a2l)
    if not found:
        raise BadInputError(f"{a2l.path.name} declares no calibration pages (no MEMORY_SEGMENT with IF_DATA XCP "
                            f"SEGMENT and PAGE blocks): which page is the {role} page is unknown")
    missing = [s.name for s in found if s.page(role) is None]
    if missing:
        raise BadInputError(f"{a2l.path.name}: segment {missing[0]} declares no {role} page "
                            f"(pages {', '.join(map(str, sorted(found[0].writable))) or 'none'})")
    return [(s, page) for s in found if (page := s.page(role)) is not None]  # every one has it (checked above)


@dataclass(frozen=True)
class PageState:
    """The pages one segment is on (GET_CAL_PAGE), named as the A2L declares them."""

    segment: Segment | None  # None: the A2L declares no segment, segment 0 was asked
    number: int
    ecu: int
    xcp: int

    def role(self, page: int) -> str:
        return self.segment.role(page) if self.segment is not None else f"page {page}"

    def as_json(self) -> dict[str, Any]:
        return {"segment": self.segment.name if self.segment else None, "number": self.number,
                "ecu": self.ecu, "xcp": self.xcp, "ecu_page": self.role(self.ecu), "xcp_page": self.role(self.xcp)}


def page_states(segments: list[Segment | None], get_page: Callable[[int, int], Any]) -> list[PageState]:
    """Per segment (``[None]``: segment 0 of an A2L that declares none) the pages the ECU and XCP are on, each read by
    ``get_page(mode, segment number)`` (GET_CAL_PAGE); a segment that declares one page is on it and nothing is
    asked (XCPlite built with single-page segments answers GET_CAL_PAGE with ERR_CMD_UNKNOWN)."""
    states = []
    for segment in segments:
        number = segment.number if segment is not None else 0
        if segment is not None and segment.single_page is not None:
            states.append(PageState(segment, number, segment.single_page, segment.single_page))
        else:
            states.append(PageState(segment, number, int(get_page(MODE_ECU, number)), int(get_page(MODE_XCP, number))))
    return states


def describe(states: list[PageState]) -> str:
    """One line: "ECU on the working page, XCP on the working page (segment params: page 0)"."""
    if not states:  # the client asks no pages of a slave without the CAL/PAG resource
        return "pages not asked: the slave offers no calibration and paging (CAL/PAG) resource"
    ecu = {s.role(s.ecu) for s in states}
    xcp = {s.role(s.xcp) for s in states}
    where = "; ".join(f"segment {s.segment.name if s.segment else s.number}: ECU page {s.ecu}, XCP page {s.xcp}"
                      for s in states)
    if len(ecu) == 1 and len(xcp) == 1:
        return f"ECU on {_page(ecu.pop())}, XCP on {_page(xcp.pop())} ({where})"
    return f"pages differ per segment ({where})"


def _page(role: str) -> str:
    return f"the {role} page" if role in ROLES else role


def summary(states: list[PageState]) -> dict[str, Any]:
    """What the recorder's snapshot and a saved file keep: the roles and every segment's numbers."""
    ecu = {s.role(s.ecu) for s in states}
    xcp = {s.role(s.xcp) for s in states}
    return {"ecu": ecu.pop() if len(ecu) == 1 else "mixed", "xcp": xcp.pop() if len(xcp) == 1 else "mixed",
            "segments": [s.as_json() for s in states]}
