"""Samples a fixed-cycle event's ECU time misses while the Ethernet packet counter skipped nothing were never
sent: the ECU skipped or ran late on those cycles (XCPlite V6.4's C_Demo: a 2 ms task that sleeps, gaps of
2.8-4.0 ms on a loaded machine with every value of its own counter there). The summary says so."""

from __future__ import annotations

from daq.recorder.xcp_tally import XcpCounts, summary_line
from daq.sources.xcp.packet_counter import STEADY, PacketCounter


def test_the_counter_is_clean_only_when_steady_and_nothing_skipped_since_asked() -> None:
    counter = PacketCounter()
    for n in range(STEADY // 2):
        counter.feed(n)
    assert not counter.clean_since_check()  # not believed yet
    for n in range(STEADY // 2, 2 * STEADY):
        counter.feed(n)
    assert counter.clean_since_check()
    counter.feed(2 * STEADY + 2)  # the last was 2 * STEADY - 1: two DTOs dropped
    assert not counter.clean_since_check() and counter.lost == 2
    counter.feed(2 * STEADY + 3)
    assert counter.clean_since_check()  # nothing since the last question
    counter.feed(2 * STEADY + 3)  # a repeated value: a slave that does not number its packets
    assert not counter.clean_since_check()


def test_summary_names_samples_never_sent() -> None:
    counts = XcpCounts("UDP 127.0.0.1:25618", {"ecuTask": True}, {"ecuTask": 4800}, {"ecuTask": 16},
                       {"ecuTask": 16})
    assert summary_line(counts).startswith(
        "XCP UDP 127.0.0.1:25618: ecuTask 4800 samples, 16 lost (all never sent: the packet counter shows every "
        "DTO came); 0 gaps")
    some = XcpCounts("UDP h:1", {"e": True}, {"e": 10}, {"e": 3}, {"e": 1})
    assert "e 10 samples, 3 lost (1 never sent: " in summary_line(some)
    assert "never sent" not in summary_line(XcpCounts("UDP h:1", {"e": True}, {"e": 10}, {"e": 3}))
