"""The simulated ECU's clock: the ECU time the simulator hands to every tick.

The simulator passes time since the ECU's power-on (it restarts after a key-off, as a
real ECU's timestamp counter does). Between ticks GET_DAQ_CLOCK needs a value too,
so the clock extrapolates from the last tick at the observed pace of simulated
versus wall time (10x when the simulator runs 10x), never past the next tick and
never backwards, until ``reboot()``.
"""

from __future__ import annotations

import threading
import time

TICK_NS = 1_000  # one DAQ timestamp tick = 1 us (GET_DAQ_RESOLUTION_INFO: UNIT_1US, 1 tick)


class EcuClock:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._pace = 1.0  # simulated ns per wall ns
        self._period_ns = 10_000_000
        self.reboot()

    def reboot(self) -> None:
        """Power-on: no tick seen yet, time counts from zero."""
        with self._lock:
            self._last_ecu_ns: int | None = None
            self._last_wall_ns = time.monotonic_ns()
            self._last_read_ns = 0

    def tick(self, ecu_time_ns: int) -> int:
        """Record a simulator tick; returns the ECU timestamp (ticks) for its DTOs."""
        wall = time.monotonic_ns()
        with self._lock:
            if self._last_ecu_ns is not None and ecu_time_ns > self._last_ecu_ns:
                step = ecu_time_ns - self._last_ecu_ns
                self._pace = 0.8 * self._pace + 0.2 * (step / max(wall - self._last_wall_ns, 1))
                self._period_ns = step
            self._last_ecu_ns, self._last_wall_ns = ecu_time_ns, wall
            return ecu_time_ns // TICK_NS

    def now_ticks(self) -> int:
        """ECU time now (GET_DAQ_CLOCK), extrapolated from the last tick."""
        wall = time.monotonic_ns()
        with self._lock:
            if self._last_ecu_ns is None:
                now = int((wall - self._last_wall_ns) * self._pace)
            else:
                ahead = min((wall - self._last_wall_ns) * self._pace, self._period_ns)
                now = self._last_ecu_ns + int(ahead)
            now = max(now, self._last_read_ns)
            self._last_read_ns = now
            return now // TICK_NS
