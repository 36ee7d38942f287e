"""An adapter's own receive clock, put on the recorder's: CAN frames and XCP samples on one time axis.

Most python-can backends stamp frames on the host's clock (pcan, kvaser, vector map their hardware clock
onto it in the driver). Others hand over the adapter's clock as it counts from the adapter's start: gs_usb
(candleLight, CANable) in microseconds of a 32-bit counter that wraps every 71.6 minutes, cantact, systec,
canalystii and etas in their own units. Recorded as they come, such frames sit decades before the
ECU's XCP samples, and an hour's log steps back by 4,295 s at the wrap: the analysis refuses both.

So the first frames decide: stamps within OTHER_CLOCK_NS (receiver.py) of the time they were read are the
host's and are kept; stamps further off are the adapter's clock, which is unwrapped where it steps back and mapped onto
the host's clock by the fit the XCP samples use (daq/sources/xcp/clock_map.py: the fastest delivery,
drift included), fed with the soonest-delivered frame of each second. A backend that stamps nothing gets
the time each frame was read.
"""

from __future__ import annotations

import numpy as np

from daq.sources.can.receiver import OTHER_CLOCK_NS
from daq.sources.xcp.clock_map import ClockMap

STEP_BACK_NS = 1_000_000_000  # the adapter's clock going back by more than this wrapped (or restarted)
FIT_EVERY_NS = 1_000_000_000  # the map is refitted with the soonest-delivered frame of each second's reads
PERIOD_SNAP_NS = 20_000_000  # a step within this of a binary counter's wrap is that wrap (reads jitter by ms)

HOST = "host"  # the backend gives no stamps: the recorder's read time
INTERFACE = "interface"  # the backend's stamps are on the host's clock
INTERFACE_CLOCK = "interface clock"  # the adapter's own clock, mapped onto the host's


class InterfaceClock:
    """Receive times on the recorder's clock from a backend's stamps and the times the frames were read."""

    def __init__(self) -> None:
        self.kind: str | None = None  # decided by the first frames
        self._map = ClockMap()
        self._carry_ns = 0  # added to the adapter's stamps: the wraps seen so far
        self._last: tuple[int, int] | None = None  # (unwrapped adapter ns, read ns) of the newest frame
        self._best: tuple[int, int] | None = None  # (adapter ns, read ns) delivered soonest since the last fit
        self._next_fit_ns = 0

    def on_host_clock(self, stamps_ns: np.ndarray, read_ns: np.ndarray) -> np.ndarray:
        """``stamps_ns`` of one read, in order of arrival, as recorder-clock times; ``read_ns`` when each was read."""
        stamps_ns, read_ns = np.asarray(stamps_ns, np.int64), np.asarray(read_ns, np.int64)
        if self.kind is None:
            self.kind = _kind(stamps_ns, read_ns)
        if self.kind == HOST:
            return read_ns
        if self.kind == INTERFACE:
            return np.where(stamps_ns > 0, stamps_ns, read_ns)
        adapter = self._unwrapped(stamps_ns, read_ns)
        fastest = int(np.argmin(read_ns - adapter))  # the frame delivered soonest: closest to the line
        if self._best is None or read_ns[fastest] - adapter[fastest] < self._best[1] - self._best[0]:
            self._best = int(adapter[fastest]), int(read_ns[fastest])
        if int(read_ns[-1]) >= self._next_fit_ns:  # a refit a second: each costs ~3 ms once the window is full
            self._map.add(np.array([self._best[0]]), np.array([self._best[1]]))
            self._best, self._next_fit_ns = None, int(read_ns[-1]) + FIT_EVERY_NS
        return self._map.map(adapter)

    def _unwrapped(self, stamps_ns: np.ndarray, read_ns: np.ndarray) -> np.ndarray:
        """The adapter's stamps continued across its wraps: where it steps back, the read clock says how far
        it went on meanwhile (to within the read jitter, which the map's fit absorbs)."""
        out = stamps_ns + self._carry_ns
        last_stamp, last_read = self._last if self._last is not None else (int(out[0]), int(read_ns[0]))
        before = np.concatenate(([last_stamp], out[:-1]))
        read_before = np.concatenate(([last_read], read_ns[:-1]))
        for k in np.flatnonzero(out < before - STEP_BACK_NS):  # a step stays one when later frames shift alike
            newest = int(out[k - 1]) if k else last_stamp
            gap = _counter_period(newest + int(read_ns[k] - read_before[k]) - int(out[k]))
            self._carry_ns += gap
            out[k:] += gap
        self._last = int(out[-1]), int(read_ns[-1])
        return out


def _counter_period(gap_ns: int) -> int:
    """The wrap of a binary counter (2**n ticks of 1 us, 10 us, 100 us or 1 ms) the gap is within
    PERIOD_SNAP_NS of, exactly; else the gap as the read clock measured it (a restart, an odd counter)."""
    for tick_ns in (1_000, 10_000, 100_000, 1_000_000):
        ticks = 1 << max(round(np.log2(max(gap_ns, tick_ns) / tick_ns)), 0)
        if abs(ticks * tick_ns - gap_ns) < PERIOD_SNAP_NS:
            return ticks * tick_ns
    return gap_ns


def _kind(stamps_ns: np.ndarray, read_ns: np.ndarray) -> str:
    stamped = stamps_ns > 0
    if not stamped.any():
        return HOST
    off = np.median(np.abs(read_ns[stamped] - stamps_ns[stamped]))
    return INTERFACE if off < OTHER_CLOCK_NS else INTERFACE_CLOCK
