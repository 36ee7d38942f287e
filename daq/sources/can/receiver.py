"""The receive path of one CAN bus, as ``CanSource`` drives it: open, ``read`` batches, close.

One implementation per kind of bus (``rx_socketcan``, ``rx_udp_multicast``, and
``rx_python_can`` for every vendor backend); each returns whole ``FrameBatch``-es,
never one object per frame, and raises ``BusGone`` when the interface fails so the
source can log it and reopen.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from coldphase.records import FrameBatch

# A receive stamp further than this from the host's time of the same frame is another clock: SocketCAN's
# hardware stamps (rx_socketcan) and a python-can backend's adapter clock (interface_clock) are judged alike.
OTHER_CLOCK_NS = 60_000_000_000


class BusGone(Exception):
    """The interface failed (went down, vanished, bus error): close and reopen."""


class Receiver(Protocol):
    description: str
    timestamps: str  # where receive times come from: "hardware", "kernel", "interface", "interface clock", "host"
    dropped: int  # frames the kernel dropped because the receiver fell behind (cumulative)

    def read(self, wait_s: float) -> FrameBatch | None:
        """Frames that arrive within ``wait_s`` (None if none); raises BusGone."""

    def close(self) -> None: ...


def payload_table(payloads: list[bytes], fd: bool) -> np.ndarray:
    """Payloads of one batch as the (n, 8) or (n, 64) table of a FrameBatch, in one scatter."""
    width = 64 if fd or any(len(p) > 8 for p in payloads) else 8
    clipped = [p[:width] for p in payloads]
    lengths = np.fromiter(map(len, clipped), np.int64, len(clipped))
    data = np.zeros((len(clipped), width), np.uint8)
    data[np.arange(width)[None, :] < lengths[:, None]] = np.frombuffer(b"".join(clipped), np.uint8)
    return data
