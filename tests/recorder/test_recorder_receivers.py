"""The receive paths: SocketCAN's raw frame bytes, a real udp_multicast bus, a real virtual bus, reconnects."""

from __future__ import annotations

import socket
import struct
import threading
import time
from pathlib import Path

import can
import numpy as np
import pytest
from tests.helpers.net import GROUP
from tests.helpers.frames import as_batch, assert_same_frames, mixed

from coldphase.errors import DeviceError
from coldphase.records import FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FLAG_RX, FrameBatch
from daq.sources.can import source as can_source
from daq.sources.can.bus import BusConfig
from daq.sources.can.source import CanSource
from daq.sources.can.receiver import BusGone
from daq.sources.can.rx_python_can import PythonCanReceiver
from daq.sources.can.rx_socketcan import parse_frames
from daq.sources.can.rx_udp_multicast import UdpMulticastReceiver


def _read_all(receiver, n: int, timeout_s: float = 10.0) -> FrameBatch:
    batches, got, deadline = [], 0, time.monotonic() + timeout_s
    while got < n and time.monotonic() < deadline:
        batch = receiver.read(0.05)
        if batch is not None:
            batches.append(batch)
            got += len(batch)
    return FrameBatch.concat(batches)


# ---- SocketCAN: struct can_frame / canfd_frame as the kernel hands them over ----------------

def _can_frame(can_id: int, data: bytes, len8_dlc: int = 0) -> bytes:
    return struct.pack("=IBBBB8s", can_id, len(data), 0, 0, len8_dlc, data)


def _canfd_frame(can_id: int, data: bytes, flags: int) -> bytes:
    return struct.pack("=IBBBB64s", can_id, len(data), flags, 0, 0, data)


def _stamp(software_ns: int, hardware_ns: int = 0) -> bytes:
    return struct.pack("<6q", software_ns // 10**9, software_ns % 10**9, 0, 0, hardware_ns // 10**9,
                       hardware_ns % 10**9)


def test_socketcan_frames_of_every_kind_become_columns() -> None:
    now = time.time_ns()
    datas = [
        _can_frame(0x123, b"\x01\x02\x03"),
        _can_frame(0x80000000 | 0x18FEF100, bytes(range(8))),
        _can_frame(0x40000000 | 0x55, b"\x00" * 4),  # remote, DLC 4
        _can_frame(0x20000000 | 0x40, bytes([0, 0x04, 0, 0, 0, 0, 96, 128])),  # error: bus-off, RX warning, counters
        _can_frame(0x7FF, bytes(range(8)), len8_dlc=12),  # classic frame with DLC 12 on the wire
        _canfd_frame(0x200, bytes(range(12)), flags=0x01),  # FD, BRS
        _canfd_frame(0x80000000 | 0x1ABCDE, bytes(range(64)), flags=0x02),  # FD, ESI, extended
    ]
    stamps = b"".join(_stamp(now + i) for i in range(len(datas)))
    batch, source = parse_frames(datas, stamps, channel_index=3)
    assert source == "kernel"
    assert batch.arbitration_id.tolist() == [0x123, 0x18FEF100, 0x55, 0x40, 0x7FF, 0x200, 0x1ABCDE]
    assert batch.flags.tolist() == [FLAG_RX, FLAG_RX | FLAG_EXTENDED, FLAG_RX | FLAG_REMOTE, FLAG_RX | FLAG_ERROR,
                                    FLAG_RX, FLAG_RX | FLAG_FD | FLAG_BRS,
                                    FLAG_RX | FLAG_FD | FLAG_ESI | FLAG_EXTENDED]
    assert batch.dlc.tolist() == [3, 8, 4, 8, 12, 9, 15]
    assert batch.lengths().tolist() == [3, 8, 0, 8, 8, 12, 64]  # an error frame keeps its payload
    assert batch.data.shape == (7, 64)
    assert batch.data[3, :8].tolist() == [0, 0x04, 0, 0, 0, 0, 96, 128]
    assert batch.data[0, :4].tolist() == [1, 2, 3, 0] and batch.data[6].tolist() == list(range(64))
    assert batch.timestamp_ns.tolist() == [now + i for i in range(7)]
    assert set(batch.channel.tolist()) == {3}


def test_socketcan_prefers_a_plausible_hardware_stamp() -> None:
    now = time.time_ns()
    frame = _can_frame(0x1, b"\x00")
    plausible, source = parse_frames([frame], _stamp(now, now - 12_345), 0)
    assert plausible.timestamp_ns.tolist() == [now - 12_345] and source == "hardware"
    other_clock, source = parse_frames([frame], _stamp(now, 5_000_000_000), 0)  # seconds since the adapter booted
    assert other_clock.timestamp_ns.tolist() == [now] and source == "kernel"
    unstamped, source = parse_frames([frame], bytes(48), 0)
    assert abs(int(unstamped.timestamp_ns[0]) - time.time_ns()) < 1e9 and source == "host"


# ---- udp_multicast: python-can's own sender, our receiver ------------------------------------

def test_udp_multicast_receives_every_kind_of_frame_in_order(udp_port: int) -> None:
    sent = mixed(700)
    receiver = UdpMulticastReceiver(BusConfig("udp_multicast", GROUP, {"port": udp_port}), 0)
    sender = can.Bus(interface="udp_multicast", channel=GROUP, port=udp_port)
    try:
        before = time.time_ns()
        for message in sent:
            sender.send(message)
        got = _read_all(receiver, len(sent))
    finally:
        sender.shutdown()
        receiver.close()
    assert_same_frames(got, as_batch(sent))
    # the kernel's stamps, in arrival order to within its own jitter: on 2 CPUs a loopback datagram is
    # sometimes stamped ~0.2 ms before the one queued ahead of it (seen once in a run of the suite)
    assert np.diff(got.timestamp_ns).min() > -5_000_000 and before <= got.timestamp_ns.min() <= time.time_ns()
    assert receiver.dropped == 0 and receiver.timestamps == "kernel"


def test_udp_multicast_skips_what_is_not_a_frame_and_other_groups(udp_port: int) -> None:
    receiver = UdpMulticastReceiver(BusConfig("udp_multicast", GROUP, {"port": udp_port}), 0)
    other = can.Bus(interface="udp_multicast", channel="239.74.163.99", port=udp_port)  # same port, other group
    sender = can.Bus(interface="udp_multicast", channel=GROUP, port=udp_port)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        other.send(can.Message(arbitration_id=0x99, data=b"x"))
        raw.sendto(b"\xc1 not msgpack", (GROUP, udp_port))
        raw.sendto(b"\x93\x01\x02\x03", (GROUP, udp_port))  # msgpack, but not a frame
        sender.send(can.Message(arbitration_id=0x11, data=b"ok", is_extended_id=False))
        got = _read_all(receiver, 1, timeout_s=2.0)
        time.sleep(0.2)
        assert receiver.read(0.2) is None
    finally:
        for bus in (sender, other):
            bus.shutdown()
        raw.close()
        receiver.close()
    assert got.arbitration_id.tolist() == [0x11] and receiver.undecodable == 2


# ---- any other backend: python-can's virtual bus through bus.recv() --------------------------

def test_python_can_backends_go_through_recv() -> None:
    sent = mixed(200)
    channel = f"rec-test-{time.monotonic_ns()}"
    receiver = PythonCanReceiver(BusConfig("virtual", channel, {}), 1)
    sender = can.Bus(interface="virtual", channel=channel)
    try:
        for message in sent:
            sender.send(message)
        got = _read_all(receiver, len(sent))
    finally:
        sender.shutdown()
        receiver.close()
    assert_same_frames(got, as_batch(sent))
    assert set(got.channel.tolist()) == {1} and receiver.timestamps == "interface"


def test_a_wrong_interface_or_channel_is_one_device_error() -> None:
    with pytest.raises(DeviceError, match="cannot open"):
        CanSource(BusConfig("socketcan", "nosuchcan0", {}))  # no SocketCAN here, or no such device


# ---- CanSource: a bus that goes away and comes back ------------------------------------------

class _FlakyReceiver:
    """Delivers 3 batches, then fails; what a vanished interface looks like to CanSource."""

    opened = 0
    # the first reopen attempts fail, as while the adapter is unplugged, then plugged in but not up
    refusals = ("cannot open fake: No such device", "cannot open fake: No such device",
                "cannot open fake: the interface is down", "cannot open fake: No such device")

    def __init__(self, config: BusConfig, channel_index: int) -> None:
        type(self).opened += 1
        if 1 < type(self).opened <= 1 + len(self.refusals):
            raise DeviceError(self.refusals[type(self).opened - 2])
        self.description, self.timestamps, self.dropped = "fake", "kernel", 7 * type(self).opened
        self.reads = 0
        self.closed = False

    def read(self, wait_s: float) -> FrameBatch | None:
        self.reads += 1
        if self.reads > 3:
            raise BusGone("ENODEV: No such device")
        time.sleep(0.01)
        return as_batch(mixed(5))

    def close(self) -> None:
        self.closed = True


def test_a_vanished_bus_is_logged_reopened_and_recording_resumes(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(can_source, "open_receiver", _FlakyReceiver)  # a bus that vanishes, as a USB adapter does
    _FlakyReceiver.opened = 0
    records = []
    source = CanSource(BusConfig("fake", "x", {}), retry_s=0.05)
    source.start(records.append)
    deadline = time.monotonic() + 5
    while sum(isinstance(r, FrameBatch) for r in records) < 6 and time.monotonic() < deadline:
        time.sleep(0.01)
    source.stop()
    drops = [r for r in records if getattr(r, "kind", "") == "can_frames_dropped"]
    records = [r for r in records if r not in drops]
    kinds = [r.kind if not isinstance(r, FrameBatch) else "frames" for r in records]
    assert kinds[:5] == ["frames", "can_timestamps", "frames", "frames", "can_bus_lost"]
    assert "can_bus_back" in kinds and kinds.index("can_bus_back") < len(kinds) - 1
    assert kinds[kinds.index("can_bus_back") + 1] == "frames"
    assert "ENODEV" in records[4].detail
    back = next(r.detail for r in records if getattr(r, "kind", "") == "can_bus_back")
    # every distinct reason of the outage, once each, first seen first (not only the last retry's)
    assert back.endswith("(meanwhile: cannot open fake: No such device; cannot open fake: the interface is down)")
    assert "(7 in all)" in drops[0].detail
    assert _FlakyReceiver.opened >= 6 and source.dropped >= 7 + 42  # drops of both sessions add up
    assert source.frames == 5 * sum(k == "frames" for k in kinds)


def test_stop_hands_over_what_the_kernel_still_holds(udp_port: int) -> None:
    """Frames already queued in the socket when stop() comes are recorded, not dropped."""
    records: list = []
    source = CanSource(BusConfig("udp_multicast", GROUP, {"port": udp_port}), read_s=0.05)
    sender = can.Bus(interface="udp_multicast", channel=GROUP, port=udp_port)
    hold = threading.Event()
    source.start(lambda r: (hold.wait(), records.append(r)))  # a slow consumer: the kernel buffers
    try:
        for message in mixed(2000):
            sender.send(message)
        time.sleep(0.2)
        stopper = threading.Thread(target=source.stop)
        stopper.start()
        hold.set()
        stopper.join(10)
    finally:
        sender.shutdown()
    frames = FrameBatch.concat([r for r in records if isinstance(r, FrameBatch)])
    assert len(frames) == 2000 and source.dropped == 0


# ---- the Source protocol: what the recorder asks every source ---------------------------------

def test_recorder_counts_each_bus_by_its_description(tmp_path: Path) -> None:
    from coldphase.runfile import open_writer, read_run
    from daq.recorder.checks import FrameChecker
    from daq.recorder.session import Cadence, Recorder
    from daq.sources.base import BusCounts

    channel = f"rec-proto-{time.monotonic_ns()}"
    source = CanSource(BusConfig("virtual", channel, {}), 0)
    sender = can.Bus(interface="virtual", channel=channel)
    stop = threading.Event()
    recorder = Recorder(open_writer(tmp_path / "run.mcap"), [source], FrameChecker(None),
                        cadence=Cadence(flush_s=0.2, tick_s=0.05))
    done: list = []
    runner = threading.Thread(target=lambda: done.append(recorder.run(stop)))
    runner.start()
    try:
        for message in mixed(300):
            sender.send(message)
        deadline = time.monotonic() + 30
        while source.frames < 300 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        stop.set()
        runner.join(timeout=60)
        sender.shutdown()
    assert source.describe() == source.config.describe()
    assert source.bus_counts() == BusCounts(300, 0, "interface", True)
    assert recorder.status().buses_down == [] and recorder.status().can
    run = read_run(tmp_path / "run.mcap")  # the receivers' counters go into the file's quality record
    assert run.quality["receiver_dropped"] == 0 and done[0].dropped == 0
    assert run.quality["buses"] == {source.describe(): {"frames": 300, "dropped": 0, "timestamps": "interface"}}
    assert len(run.frames) == 300
