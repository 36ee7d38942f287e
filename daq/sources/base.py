"""What every source of the recorder looks like: ``start(sink)``, then records into the sink, then ``stop()``.

A source (CAN frames, XCP DAQ, ...) runs its own thread and hands columnar records
(``coldphase/records.py``) to one callable sink; the recorder's sink queues them for the
single writer thread, so the file format never knows how many sources there are and
a new transport is one new module.
"""

from __future__ import annotations

from typing import Callable, Protocol

from coldphase.records import FrameBatch, RecorderEvent, SignalBatch, XcpDaqBatch

Record = FrameBatch | SignalBatch | XcpDaqBatch | RecorderEvent
Sink = Callable[[Record], None]


class Source(Protocol):
    def start(self, sink: Sink) -> None:
        """Begin delivering records; a bus or ECU that cannot be reached raises a UserError here."""

    def stop(self) -> None:
        """Stop and return once every record received so far went to the sink."""
