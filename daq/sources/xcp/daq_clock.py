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

from pyxcp.types import XcpResponseError

from daq.sources.xcp.policy import CollectingPolicy

POLL_INTERVAL_S = 1.0
UNANSWERED_LIMIT = 3  # requests without any answer before a slave that never answered is not asked again


class DaqClockPoller:
    """Asks the slave for its DAQ clock once a second while DAQ runs, if it answers at all.

    ``offered`` is None until the slave answered or refused: a slave that refuses the optional
    command (an ERR packet), or never answers it in UNANSWERED_LIMIT requests, is not asked
    again; one whose DTO timestamps are 1 or 2 bytes (they wrap too fast to unwrap a read made
    between packets) is not asked at all. The envelope of the DTOs alone maps its clock then."""

    def __init__(self, interval_s: float = POLL_INTERVAL_S) -> None:
        self.interval_s = interval_s
        self.offered: bool | None = None
        self.pairs = 0
        self.best_round_trip_ns: int | None = None
        self._unanswered = 0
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
        except XcpResponseError:  # ERR_CMD_UNKNOWN and the like: an optional command this slave lacks
            if self.offered is None:
                self.offered = False
            return None
        except Exception:  # a timeout or a lost answer: the stall check decides about the slave itself
            self._unanswered += 1
            if self.offered is None and self._unanswered >= UNANSWERED_LIMIT:
                self.offered = False  # a slave that ignores the command must not hold up every flush
            return None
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
