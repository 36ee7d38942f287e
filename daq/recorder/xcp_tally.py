"""What the terminal says of an XCP recording: samples and losses per event, the ECU lost and back.

The XCP source already reports all of it as records for the file (a ``SignalBatch`` per event,
the events ``xcp_samples_lost``, ``xcp_connection_lost``, ``xcp_gap`` and at the end
``xcp_stats``). The writer thread hands each one here once written, so the terminal says what the
file holds, and the recorder needs no handle on the XCP source (whose pyxcp import costs seconds a
CAN-only recording should not pay).
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field

from coldphase.records import RecorderEvent, SignalBatch


@dataclass(frozen=True)
class Notice:
    """A line for the operator, the moment the recorder knows it."""

    kind: str  # "lost" or "back"
    text: str


@dataclass
class XcpCounts:
    """The tally at one moment: per event samples and lost samples, gaps in seconds, reconnects."""

    endpoint: str
    cyclic: dict[str, bool]  # event -> has a fixed cycle (losses are counted from ECU-time gaps)
    samples: dict[str, int] = field(default_factory=dict)
    lost: dict[str, int] = field(default_factory=dict)
    not_sent: dict[str, int] = field(default_factory=dict)  # of lost: never sent (the packet counter skipped none)
    gaps_s: list[float] = field(default_factory=list)
    reconnects: int = 0
    down: str | None = None  # why, while the ECU is lost
    lost_packets: int = 0  # DTOs the slave's transport counter skipped (known at the end)

    @property
    def total_samples(self) -> int:
        return sum(self.samples.values())

    @property
    def total_lost(self) -> int:
        return sum(self.lost.values())


class XcpTally:
    """Fed by the writer thread, read by the live view and the summary (hence the lock)."""

    def __init__(self, endpoint: str, cyclic: dict[str, bool]) -> None:
        self._counts = XcpCounts(endpoint, dict(cyclic), {name: 0 for name in cyclic}, {name: 0 for name in cyclic})
        self._notices: list[Notice] = []
        self._final_reconnects: int | None = None
        self._lost_packets = 0
        self._lock = threading.Lock()

    def observe(self, record: object) -> None:
        with self._lock:
            if isinstance(record, SignalBatch):
                self._counts.samples[record.raster] = self._counts.samples.get(record.raster, 0) + len(record)
            elif isinstance(record, RecorderEvent) and record.kind.startswith("xcp_"):
                try:
                    self._event(record.kind, json.loads(record.detail))
                except (ValueError, KeyError, TypeError):  # runs in the writer thread: a count the terminal
                    return  # cannot read must not stop the file, which has the event as it came

    def _event(self, kind: str, detail: dict) -> None:
        counts = self._counts
        if kind == "xcp_samples_lost":
            counts.lost[detail["raster"]] = counts.lost.get(detail["raster"], 0) + int(detail["lost"])
            if detail.get("not_sent"):
                counts.not_sent[detail["raster"]] = counts.not_sent.get(detail["raster"], 0) + int(detail["lost"])
        elif kind == "xcp_connection_lost":
            counts.down = str(detail["reason"])
            self._notices.append(Notice("lost", f"{counts.endpoint}: ECU lost ({counts.down}); reconnecting"))
        elif kind == "xcp_gap":
            counts.down = None
            counts.gaps_s.append(float(detail["duration_s"]))
            counts.reconnects += 1
            self._notices.append(Notice("back", f"{counts.endpoint}: ECU back, samples again after a "
                                                f"{detail['duration_s']:.1f} s gap"))
        elif kind == "xcp_stats":  # the source's own count at the end: reconnects with no sample after
            self._final_reconnects = int(detail["reconnects"])
            self._lost_packets = int(detail.get("lost_packets", 0))

    def take_notices(self) -> list[Notice]:
        """The lines not shown yet (each is shown once)."""
        with self._lock:
            notices, self._notices = self._notices, []
        return notices

    def counts(self) -> XcpCounts:
        with self._lock:
            c = self._counts
            reconnects = c.reconnects if self._final_reconnects is None else self._final_reconnects
            return XcpCounts(c.endpoint, dict(c.cyclic), dict(c.samples), dict(c.lost), dict(c.not_sent),
                             list(c.gaps_s), reconnects, c.down, self._lost_packets)


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def gaps_and_reconnects(counts: XcpCounts) -> str:
    """``1 gap (6.3 s), 1 reconnect``: each gap's length, from the last sample before to the first after."""
    gaps = _plural(len(counts.gaps_s), "gap")
    if counts.gaps_s:
        gaps += f" ({', '.join(f'{g:.1f} s' for g in counts.gaps_s)})"
    return f"{gaps}, {_plural(counts.reconnects, 'reconnect')}"


def _not_sent(counts: XcpCounts, name: str) -> str:
    """Lost samples the ECU never sent: its packet counter skipped nothing, so its task skipped or ran late on
    those cycles (XCPlite V6.4's C_Demo on a loaded machine), and nothing was lost on the way."""
    n = counts.not_sent.get(name, 0)
    if not n:
        return ""
    return f" ({'all' if n == counts.lost.get(name, 0) else n} never sent: the packet counter shows every DTO came)"


def summary_line(counts: XcpCounts) -> str:
    """``XCP UDP 127.0.0.1:25555: mainloop 17458 samples (...); 1 gap (6.3 s), 1 reconnect``."""
    events = []
    for name, samples in counts.samples.items():
        if counts.cyclic.get(name, True):
            events.append(f"{name} {samples} samples, {counts.lost.get(name, 0)} lost{_not_sent(counts, name)}")
        else:  # an event without a fixed cycle: an ECU-time gap is no proof of a lost sample
            events.append(f"{name} {samples} samples (no fixed cycle: losses not countable)")
    line = f"XCP {counts.endpoint}: {'; '.join(events)}; {gaps_and_reconnects(counts)}"
    if counts.lost_packets:  # whatever the events' cycles: the slave numbered its packets and skipped these
        line += f"; {_plural(counts.lost_packets, 'DTO packet')} lost (the transport counter skipped them)"
    if counts.down is not None:
        line += f"; the ECU was still lost at the end ({counts.down})"
    return line
