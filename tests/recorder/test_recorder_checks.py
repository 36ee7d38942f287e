"""Record-time checks: exact counts for known faults, and lost frames found from the alive counters."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from tests.helpers.frames import as_batch, ems, faulty

from coldphase.codec import load_dbc
from daq.recorder.checks import FrameChecker, key_label, rules_from_dbc
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FrameBatch
from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate

DB = load_dbc()


def _stamped(batch: FrameBatch, period_ns: int = 1_000_000) -> FrameBatch:
    batch.timestamp_ns = np.arange(len(batch), dtype=np.int64) * period_ns
    return batch


def test_rules_come_from_the_dbc_names() -> None:
    rules = {r.name: r for r in rules_from_dbc(DB).values()}
    assert rules["EMS_1"].checksum_byte == 7 and rules["EMS_1"].counter.name == "EMS_1_Counter"
    assert rules["EMS_2"].counter.name == "EMS_2_Counter"  # not EMS_FuelConsCounter, the fuel counter
    assert rules["ESP_1"].checksum_byte is None and rules["ESP_1"].counter is None
    assert {r.length for r in rules.values()} == {8}


def test_known_faults_are_counted_exactly_and_flagged_invalid() -> None:
    messages, expected, unknown = faulty()
    batch = _stamped(as_batch(messages))
    checker = FrameChecker(DB)
    half = len(batch) // 2  # split mid-stream: counters continue across batches
    valid = np.concatenate([checker.check(batch.take(slice(0, half))), checker.check(batch.take(slice(half, None)))])
    quality = checker.quality()
    for label, counts in expected.items():
        assert {k: quality["messages"][label][k] for k in counts} == counts
    assert quality["unknown_ids"] == unknown
    assert quality["frames"] == len(batch)
    assert int((~valid).sum()) == 5  # 3 checksum failures + 2 wrong DLC; nothing else is invalid


def test_simulated_vehicle_is_clean_and_lost_frames_are_found() -> None:
    frames = broadcast_frames(simulate(SimConfig(cycle="us06")))
    clean = FrameChecker(DB)
    assert clean.check(frames).all()
    quality = clean.quality()
    assert all(m["counter_jumps"] == 0 and m["checksum_failures"] == 0 for m in quality["messages"].values())
    assert quality["unknown_ids"] == {}

    ems1 = np.flatnonzero(frames.arbitration_id == 0xC0)
    gone = ems1[[1000, 5000, 5001, 5002, 9000]]
    keep = np.ones(len(frames), bool)
    keep[gone] = False
    lossy = FrameChecker(DB)
    lossy.check(frames.take(keep))
    assert lossy.quality()["messages"]["0x0C0"]["frames_lost"] == 5
    assert lossy.quality()["messages"]["0x0C0"]["counter_jumps"] == 3


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(1, 998), unique=True, max_size=60), st.integers(1, 7))
def test_any_loss_shorter_than_the_counter_wrap_is_counted(dropped: list[int], batches: int) -> None:
    keep = np.ones(1000, bool)
    keep[dropped] = False
    # 16 or more consecutive losses wrap the 4-bit counter: no checker can see those
    edges = np.flatnonzero(np.diff(np.concatenate([[1], keep.astype(np.int8), [1]])))
    assume(not len(edges) or (edges[1::2] - edges[::2]).max() < 16)
    frames = _stamped(as_batch([ems(0xD0, i) for i in range(1000)]), period_ns=10_000_000).take(keep)
    checker = FrameChecker(DB)
    for part in np.array_split(np.arange(len(frames)), batches):
        checker.check(frames.take(part))
    assert checker.quality()["messages"]["0x0D0"]["frames_lost"] == len(dropped)


def test_a_long_silence_restarts_counting() -> None:
    frames = _stamped(as_batch([ems(0xC0, i) for i in range(40)]), period_ns=10_000_000)
    frames.timestamp_ns[20:] += 5_000_000_000  # key off for 5 s; the counter restarts elsewhere
    frames.data[20:, 6] = (np.arange(20) + 9) % 16
    frames.data[:, 7] = (frames.data[:, :7].astype(int).sum(1) + 0xC0) % 256
    checker = FrameChecker(DB, restart_s=1.0)
    checker.check(frames)
    assert checker.quality()["messages"]["0x0C0"]["counter_jumps"] == 0


def test_error_remote_extended_and_other_channels_are_kept_apart() -> None:
    batch = as_batch([ems(0xC0, 0), ems(0xC0, 1)])
    batch = FrameBatch.concat([batch, batch])
    batch.channel[2:] = 1
    batch.flags[3] |= FLAG_EXTENDED
    batch.flags[1] |= FLAG_ERROR
    checker = FrameChecker(DB)
    checker.check(_stamped(batch))
    quality = checker.quality()
    assert quality["messages"]["0x0C0"]["frames"] == 1
    assert quality["messages"]["0x0C0@1"]["frames"] == 1
    assert quality["unknown_ids"] == {"0x000000C0@1": 1}
    assert quality["error_frames"] == {"0xC0": 1}
    assert key_label((3 << 32) | (1 << 31) | 0x18FEF100) == "0x18FEF100@3"


def test_without_a_dbc_nothing_is_unknown_and_everything_is_counted() -> None:
    checker = FrameChecker(None)
    checker.check(_stamped(as_batch([ems(0xC0, 0), ems(0xD0, 0), ems(0xD0, 1)])))
    quality = checker.quality()
    assert quality["unknown_ids"] == {} and quality["unchecked_ids"] == {"0x0C0": 1, "0x0D0": 2}
