"""Deterministic frame sets the recorder tests send on a real bus and then look for in the file."""

from __future__ import annotations

import can
import numpy as np

from coldphase.records import FLAG_RX, FrameBatch
from daq.sources.can.rx_python_can import messages_to_frames


def _checksum(frame_id: int, payload: bytearray) -> int:
    return (sum(payload[:7]) + (frame_id & 0xFF)) % 256


def ems(frame_id: int, counter: int, *, bad_checksum: bool = False, dlc: int = 8) -> can.Message:
    """An EMS_1 (0xC0) or EMS_2 (0xD0) frame with the contract's alive counter and checksum."""
    payload = bytearray([0x20, 0x03, 0x10, 0x27, 0x00, 0x00, counter % 16, 0])
    payload[7] = _checksum(frame_id, payload) ^ (0x5A if bad_checksum else 0)
    return can.Message(arbitration_id=frame_id, data=bytes(payload[:dlc]), is_extended_id=False)


def mixed(n: int) -> list[can.Message]:
    """Every kind of frame the recorder must keep: standard, extended, FD (BRS, ESI), remote, error."""
    rng = np.random.default_rng(7)
    messages = []
    for i in range(n):
        kind = i % 7
        if kind == 0:
            messages.append(can.Message(arbitration_id=0x100 + i % 50, data=i.to_bytes(8, "little"),
                                        is_extended_id=False))
        elif kind == 1:
            messages.append(can.Message(arbitration_id=0x18FEF100 + i % 5, data=i.to_bytes(4, "little"),
                                        is_extended_id=True))
        elif kind == 2:
            size = int(rng.choice([12, 16, 20, 24, 32, 48, 64]))
            messages.append(can.Message(arbitration_id=0x200 + i % 3, data=rng.bytes(size), is_fd=True,
                                        bitrate_switch=bool(i % 2), error_state_indicator=bool(i % 3 == 0),
                                        is_extended_id=False))
        elif kind == 3:
            messages.append(can.Message(arbitration_id=0x300, is_remote_frame=True, dlc=i % 9, is_extended_id=False))
        elif kind == 4:
            # bus-off class; controller RX warning, bit-stuffing violation, error counters (linux/can/error.h)
            messages.append(can.Message(arbitration_id=0x40, is_error_frame=True, dlc=8,
                                        data=bytes([0, 0x04, 0x04, 0, 0, 0, i % 256, 128]), is_extended_id=False))
        elif kind == 5:
            messages.append(can.Message(arbitration_id=0x7FF, data=b"", is_extended_id=False))
        else:
            messages.append(ems(0xC0, i // 7))
    return messages


def faulty() -> tuple[list[can.Message], dict[str, dict[str, int]], dict[str, int]]:
    """EMS frames with known faults, and the per-id counts the recorder must report for them."""
    messages = []
    counter = 0
    for i in range(400):  # EMS_1: 3 checksum failures, 2 wrong DLC, counter jumps 3 and 5 (2 + 4 lost)
        if i == 100:
            counter += 2
        if i == 250:
            counter += 4
        messages.append(ems(0xC0, counter, bad_checksum=i in (10, 11, 300), dlc=6 if i in (50, 51) else 8))
        counter += 1
        messages.append(ems(0xD0, i))  # EMS_2: clean
        if i % 40 == 0:
            messages.append(can.Message(arbitration_id=0x555, data=b"\x00", is_extended_id=False))
    expected = {
        "0x0C0": {"frames": 400, "checksum_failures": 3, "wrong_dlc": 2, "counter_jumps": 2, "frames_lost": 6},
        "0x0D0": {"frames": 400, "checksum_failures": 0, "wrong_dlc": 0, "counter_jumps": 0, "frames_lost": 0},
    }
    return messages, expected, {"0x555": 10}


def as_batch(messages: list[can.Message]) -> FrameBatch:
    """What the file must hold for ``messages`` (timestamps aside), as received frames."""
    batch = messages_to_frames(messages, 0)
    batch.flags |= FLAG_RX
    return batch


def assert_same_frames(got: FrameBatch, want: FrameBatch) -> None:
    """Same frames in the same order: ids, flags, DLC and every payload byte."""
    assert len(got) == len(want), f"{len(got)} frames in the file, {len(want)} sent"
    np.testing.assert_array_equal(got.arbitration_id, want.arbitration_id)
    np.testing.assert_array_equal(got.flags, want.flags)
    np.testing.assert_array_equal(got.dlc, want.dlc)
    lengths = want.lengths()
    width = max(got.data.shape[1], want.data.shape[1])
    pad = lambda d: np.pad(d, ((0, 0), (0, width - d.shape[1])))  # noqa: E731
    mask = np.arange(width)[None, :] < lengths[:, None]
    np.testing.assert_array_equal(np.where(mask, pad(got.data), 0), np.where(mask, pad(want.data), 0))
