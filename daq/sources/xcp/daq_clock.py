"""GET_DAQ_CLOCK time correlation: the ECU's clock read on request, once a second.

A slave that packs many samples into one packet (every ~100 ms) shows the recorder each
sample late by up to the packing time; the clock map's envelope finds the fastest delivery
only after many packets. A GET_DAQ_CLOCK answer is a sample of the same DAQ clock whose
delay is at most the command's round trip (~0.3 ms on Ethernet), so one such pair puts the
map within that of the slave's clock from the first second on. The answer is read in the
legacy layout (pyxcp asks for the extended one only after TIME_CORRELATION_PROPERTIES,
which we do not send): 4 bytes in the DAQ timestamp unit of GET_DAQ_RESOLUTION_INFO.
"""

from __future__ import annotations

import time
from typing import Any

from daq.sources.xcp.policy import CollectingPolicy

POLL_INTERVAL_S = 1.0


class DaqClockPoller:
    """Asks the slave for its DAQ clock once a second while DAQ runs, if it answers at all.

    ``offered`` is None until the first request, then whether the slave answered it: a slave
    that refuses the optional command (ERR_CMD_UNKNOWN) or cannot be placed on the DTOs'
    time line (1- or 2-byte DTO timestamps wrap too fast to unwrap a read made between
    packets) is not asked again; the envelope of the DTOs alone maps its clock then."""

    def __init__(self, interval_s: float = POLL_INTERVAL_S) -> None:
        self.interval_s = interval_s
        self.offered: bool | None = None
        self.pairs = 0
        self.best_round_trip_ns: int | None = None
        self._next = 0.0

    def new_session(self) -> None:
        """A new connection: its clock may have restarted, so read it at once."""
        self._next = 0.0

    def poll(self, master: Any, policy: CollectingPolicy) -> tuple[int, int] | None:
        """(ECU ns, recorder ns) of one clock read when one is due, else None."""
        if self.offered is False or time.monotonic() < self._next or not policy.can_place_clock_reads:
            return None
        self._next = time.monotonic() + self.interval_s
        sent = time.time_ns()
        try:
            ticks = int(master.getDaqClock().timestamp)
        except Exception:  # pyxcp raises its response error or a timeout alike
            if self.offered is None:
                self.offered = False  # never answered: an optional command this slave lacks
            return None  # answered before: a late or lost answer, the stall check decides about the slave
        received = time.time_ns()  # the slave read its clock between sent and received
        self.offered = True
        ecu_ns = policy.ecu_ns_of_clock(ticks)
        if ecu_ns is None:
            return None
        self.pairs += 1
        trip = received - sent
        self.best_round_trip_ns = trip if self.best_round_trip_ns is None else min(self.best_round_trip_ns, trip)
        return ecu_ns, received

    def summary(self) -> dict[str, Any]:
        best = self.best_round_trip_ns
        return {"offered": self.offered, "pairs": self.pairs,
                "best_round_trip_ms": None if best is None else round(best / 1e6, 3)}
