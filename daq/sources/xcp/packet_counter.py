"""DTOs the slave dropped, counted from the XCP on Ethernet header's packet counter (CTR).

An event without a fixed cycle gives no way to tell a lost sample from a late one by ECU time. But a
slave that numbers every packet it sends (responses, events, DTOs) in one 16-bit sequence shows a
loss as a step of more than one: Vector's XCPlite adds the packets its transmit queue dropped to the
counter (``xcpethtl.c``: "Account for any lost packets in the counter"), and a datagram lost on the
network leaves the same hole. pyxcp hands each received packet's counter to the policy and checks
nothing itself, so this is counted here. A slave that does not keep the counter (always 0, or the
same value repeated: pyxcp's own comments name such transports; XCP on CAN has none) never counts
as losing anything: the count starts only after ``STEADY`` steps of exactly one, and one repeated
value turns it off for the session. A packet behind the highest counter seen (a reordered UDP datagram)
takes back the loss its successor counted.

The counter also tells what ECU time cannot: on an event with a fixed cycle, a gap of 1.5 cycles or more
between two samples is a sample lost on the way or one the ECU never sent (a task that slept too long:
XCPlite V6.4's C_Demo, 2 ms ``ecuTask``, gaps of 2.8-4.0 ms on a loaded machine with every value of its
own counter there). ``clean_since_check`` says, for the DTOs received since it was last asked, that none
is missing.
"""

from __future__ import annotations

STEADY = 16  # steps of exactly one before a larger step is believed to be a loss
_HALF = 0x8000  # a step this large or more is the counter going back (reordering), not 32768 losses


class PacketCounter:
    """Fed the counter of every packet the slave sent, in the order they came."""

    def __init__(self) -> None:
        self.lost = 0
        self._highest: int | None = None
        self._steady = 0
        self._off = False
        self._checked = 0  # ``lost`` when clean_since_check was last asked

    def feed(self, counter: int) -> None:
        counter &= 0xFFFF
        if self._highest is None:
            self._highest = counter
            return
        if self._off:
            return
        step = (counter - self._highest) & 0xFFFF
        if step == 0:
            self._off = True  # a slave that does not number its packets
        elif step < _HALF:
            if self._steady >= STEADY:
                self.lost += step - 1
            self._steady = self._steady + 1 if step == 1 else self._steady
            self._highest = counter
        elif self.lost:
            self.lost -= 1  # a late datagram, counted lost when the one after it came first

    def clean_since_check(self) -> bool:
        """Whether the counter is believed (steady, not switched off) and skipped nothing since the last call:
        then every DTO the slave sent in between came, and a gap in an event's ECU time is the ECU's own."""
        clean = not self._off and self._steady >= STEADY and self.lost == self._checked
        self._checked = self.lost
        return clean
