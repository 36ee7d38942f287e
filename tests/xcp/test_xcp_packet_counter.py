"""DTOs a slave dropped, from the XCP on Ethernet packet counter (daq/sources/xcp/packet_counter.py): the
sequence XCPlite sends when its transmit queue overflows (the counter jumps by the packets dropped), a
reordered datagram, the 16-bit wrap, and slaves that keep no counter; and the summary line that says so."""

from __future__ import annotations

from daq.recorder.xcp_tally import XcpCounts, summary_line
from daq.sources.xcp.packet_counter import STEADY, PacketCounter


def _fed(counters) -> int:
    counter = PacketCounter()
    for value in counters:
        counter.feed(value)
    return counter.lost


def test_a_jump_is_the_packets_dropped_across_the_wrap():
    start = 65536 - STEADY - 3
    steady = list(range(start, start + STEADY + 1))
    assert _fed(steady + [v & 0xFFFF for v in range(start + STEADY + 1, start + STEADY + 40)]) == 0  # wraps
    assert _fed(steady + [(start + STEADY + 1 + 4) & 0xFFFF]) == 4  # XCPlite: ctr += lost packets


def test_a_late_datagram_is_no_loss_and_a_slave_without_a_counter_loses_nothing():
    steady = list(range(STEADY + 1))
    assert _fed(steady + [STEADY + 2, STEADY + 3, STEADY + 1, STEADY + 4]) == 0  # one datagram came late
    assert _fed([0] * 100) == 0  # never numbered
    assert _fed(steady + [STEADY, STEADY + 9]) == 0  # a repeated value: a counter not kept, off for the session
    assert _fed([0, 5, 9, 200]) == 0  # no steady run of single steps yet: nothing believed


def test_the_summary_names_the_dropped_packets():
    counts = XcpCounts("TCP 127.0.0.1:5555", {"event": False}, {"event": 19053}, {"event": 0}, lost_packets=1367)
    assert summary_line(counts) == ("XCP TCP 127.0.0.1:5555: event 19053 samples (no fixed cycle: losses not "
                                    "countable); 0 gaps, 0 reconnects; 1367 DTO packets lost (the transport "
                                    "counter skipped them)")
    assert "lost" not in summary_line(XcpCounts("UDP h:1", {"e": False}, {"e": 5}, {"e": 0}))
