"""Our hand-written CDR is what ROS 2 tools read: mcap-ros2-support decodes our messages.

mcap-ros2-support is the reference decoder Foxglove-style tools follow; it parses the
schemas we embed and walks the bytes element by element, so any alignment or length
mistake in coldphase/runfile/cdr.py shows up here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.helpers.runfile_synth import frames, signals, xcp

from mcap_ros2.reader import read_ros2_messages  # the reference ROS 2 decoder (a test extra)

from coldphase.runfile import cdr, open_writer, read_run
from coldphase.runfile.cdr import CdrError, decode_frames, decode_signals, encode_frames
from coldphase.records import FLAG_ERROR, FLAG_RX, FrameBatch



def test_reference_decoder_reads_our_frames_signals_and_packets(tmp_path: Path) -> None:
    batch, sig, packets = frames(3_000, seed=5), signals(700, seed=5), xcp(50, seed=5)
    path = tmp_path / "ros.mcap"
    with open_writer(path) as writer:
        writer.write_frames(batch)
        for s in sig.values():
            writer.write_signals(s)
        writer.write_xcp(packets)

    decoded = {m.channel.topic: m.ros_msg for m in read_ros2_messages(
        str(path), topics=["/can/frames", "/ecu/10ms", "/ecu/100ms", "/xcp/daq"], log_time_order=False)}

    msg = decoded["/can/frames"]
    np.testing.assert_array_equal(np.asarray(msg.timestamp_ns, np.uint64), batch.timestamp_ns.view(np.uint64))
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.channel), np.uint8), batch.channel)
    np.testing.assert_array_equal(np.asarray(msg.arbitration_id, np.uint32), batch.arbitration_id)
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.flags), np.uint8), batch.flags)
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.dlc), np.uint8), batch.dlc)
    valid = np.arange(64)[None, :] < batch.lengths()[:, None]
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.data), np.uint8), batch.data[valid])

    fast = decoded["/ecu/10ms"]
    assert list(fast.names) == sig["10ms"].names and list(fast.units) == sig["10ms"].units
    np.testing.assert_array_equal(np.asarray(fast.values).reshape(700, 5), sig["10ms"].values)
    np.testing.assert_array_equal(np.asarray(decoded["/ecu/100ms"].timestamp_ns, np.int64),
                                  sig["100ms"].timestamp_ns)

    daq = decoded["/xcp/daq"]
    np.testing.assert_array_equal(np.asarray(daq.ecu_time_ns), packets.ecu_time_ns)
    np.testing.assert_array_equal(np.asarray(daq.length), packets.length)
    np.testing.assert_array_equal(np.frombuffer(bytes(daq.data), np.uint8), packets.data)


def test_malformed_messages_raise_cdr_error_not_anything_else() -> None:
    good = encode_frames(frames(50, seed=6))
    for bad in (b"", b"\x00\x00\x00\x00", good[:-1], good[:10], good[:4] + b"\xff" * 8):
        with pytest.raises(CdrError):
            decode_frames(bad)
    with pytest.raises(CdrError):
        decode_signals(good, "10ms")  # a frame batch is not a signal batch


def _bus_with_errors() -> FrameBatch:
    """Two data frames around a SocketCAN error frame: controller RX warning (data[1] = 0x04),
    bit-stuffing violation (data[2] = 0x04), error counters TX 96 / RX 128 (data[6:8])."""
    data = np.zeros((3, 8), np.uint8)
    data[0, :2] = 1, 2
    data[1] = [0, 0x04, 0x04, 0, 0, 0, 96, 128]
    data[2, :3] = 7, 8, 9
    return FrameBatch(np.array([1_760_000_000_000_000_000, 1_760_000_000_000_100_000, 1_760_000_000_000_200_000]),
                      np.zeros(3, np.uint8), np.array([0x100, 0x20000004 & 0x1FFFFFFF, 0x101], np.uint32),
                      np.array([FLAG_RX, FLAG_RX | FLAG_ERROR, FLAG_RX], np.uint8), np.array([2, 8, 3], np.uint8), data)


@pytest.mark.parametrize("suffix", [".mcap", ".mf4"])
def test_an_error_frame_keeps_its_payload_the_controller_state_and_counters(tmp_path: Path, suffix: str) -> None:
    batch = _bus_with_errors()
    path = tmp_path / f"errors{suffix}"
    with open_writer(path) as writer:
        writer.write_frames(batch)
    back = read_run(path).frames
    np.testing.assert_array_equal(back.flags, batch.flags)
    np.testing.assert_array_equal(back.data[:, :8], batch.data)


def test_a_file_from_before_error_payloads_were_kept_still_reads() -> None:
    """Then an error frame's bytes were not written: the message is shorter by them, and reads back
    with the error frame's payload empty."""
    batch = _bus_with_errors()
    old = cdr._Writer()
    old.array(batch.timestamp_ns.view(np.uint64), "<u8")
    for column, dtype in ((batch.channel, "u1"), (batch.arbitration_id, "<u4"), (batch.flags, "u1"),
                          (batch.dlc, "u1")):
        old.array(column, dtype)
    old.array(np.concatenate([batch.data[0, :2], batch.data[2, :3]]), "u1")
    back = decode_frames(old.bytes())
    np.testing.assert_array_equal(back.data[[0, 2]], batch.data[[0, 2]])
    assert not back.data[1].any()
