"""The simulated ECU's clock: the ECU time the simulator hands to every tick.

The simulator passes time since the ECU's power-on (it restarts after a key-off, as a
real ECU's timestamp counter does). The simulated ECU's time only exists at its ticks, so
GET_DAQ_CLOCK answers the last tick's time: never ahead of the true time (a clock read must
not arrive before its ECU time, as no DTO does), at most one tick period behind; before the
first tick of a power-on it reads zero.
"""

from __future__ import annotations

import threading

TICK_NS = 1_000  # one DAQ timestamp tick = 1 us (GET_DAQ_RESOLUTION_INFO: UNIT_1US, 1 tick)


class EcuClock:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.reboot()

    def reboot(self) -> None:
        """Power-on: no tick seen yet, time counts from zero."""
        with self._lock:
            self._last_ecu_ns = 0

    def tick(self, ecu_time_ns: int) -> int:
        """Record a simulator tick; returns the ECU timestamp (ticks) for its DTOs."""
        with self._lock:
            self._last_ecu_ns = max(self._last_ecu_ns, ecu_time_ns)
            return ecu_time_ns // TICK_NS

    def now_ticks(self) -> int:
        """ECU time now (GET_DAQ_CLOCK): that of the last tick."""
        with self._lock:
            return self._last_ecu_ns // TICK_NS
