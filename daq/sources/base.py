"""What every source of the recorder looks like: ``start(sink)``, then records into the sink, then ``stop()``.

A source (CAN frames, XCP DAQ, ...) runs its own thread and hands columnar records
(``coldphase/records.py``) to one callable sink; the recorder's sink queues them for the
single writer thread, so the file format never knows how many sources there are and
a new transport is one new module. What the recorder shows and keeps about a source (its
description, and for a bus its frame and drop counters) is asked through the same protocol, so
the recorder knows no source type.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

from coldphase.records import FrameBatch, RecorderEvent, SignalBatch, XcpDaqBatch

Record = FrameBatch | SignalBatch | XcpDaqBatch | RecorderEvent
Sink = Callable[[Record], None]


@dataclass(frozen=True)
class BusCounts:
    """A bus receiver's counters, as the run file's quality and the live view show them."""

    frames: int  # received and handed to the sink
    dropped: int  # lost before the recorder read them (the kernel's drops: zero is the goal)
    timestamps: str  # where receive times come from ("kernel", "hardware", "interface", "interface clock", "host")
    connected: bool


class Source(Protocol):
    def start(self, sink: Sink) -> None:
        """Begin delivering records; a bus or ECU that cannot be reached raises a UserError here."""

    def stop(self) -> None:
        """Stop and return once every record received so far went to the sink; on a source never
        started, close what it opened."""

    def describe(self) -> str:
        """The source in a few words, as the recorder names it ("socketcan vcan0", "XCP UDP 127.0.0.1:5555")."""

    def bus_counts(self) -> BusCounts | None:
        """This bus's counters; None for a source that is no bus (XCP counts in its own events)."""
