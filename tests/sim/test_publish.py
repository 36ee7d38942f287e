"""The simulated car on real python-can buses: in-process virtual, and udp_multicast across processes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time

import can
import numpy as np
import pytest

from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.publisher import EVENT_10MS, EVENT_100MS, Publisher
from daq.sim.ecu.signals import broadcast_frames, ecu_samples
from daq.sim.simulator import SimConfig, simulate


class RecordingSlave:
    """Stands in for the XCP slave: records the event calls and what the memory held at each."""

    def __init__(self, memory: EcuMemory) -> None:
        self.memory = memory
        self.events: list[tuple[int, int, float]] = []
        self.resets = 0

    def trigger_event(self, event_channel: int, ecu_time_ns: int) -> None:
        self.events.append((event_channel, ecu_time_ns, self.memory.value("IgnAngleAct")))

    def reset(self) -> None:
        self.resets += 1


@pytest.fixture(scope="module")
def short_run():
    return simulate(SimConfig(cycle="us06", seed=3))


def test_every_frame_arrives_on_a_virtual_bus_at_100x(short_run):
    frames = broadcast_frames(short_run)
    ecu = ecu_samples(short_run)
    channel = f"sim-{os.getpid()}"
    received: list[can.Message] = []
    with can.Bus(interface="virtual", channel=channel) as tx, can.Bus(interface="virtual", channel=channel) as rx:
        done = threading.Event()

        def drain() -> None:
            while not done.is_set() or True:
                m = rx.recv(0.5)
                if m is None:
                    if done.is_set():
                        return
                    continue
                received.append(m)

        reader = threading.Thread(target=drain)
        reader.start()
        memory = EcuMemory()
        slave = RecordingSlave(memory)
        stats = Publisher(frames, ecu, tx, speedup=100.0, memory=memory, slaves=[slave]).run()
        done.set()
        reader.join()
    assert stats.frames_sent == len(frames) == len(received)
    ids = np.array([m.arbitration_id for m in received])
    assert np.array_equal(np.sort(ids), np.sort(frames.arbitration_id))
    # Paced to simulated time: never faster than 100x. How much slower a loaded machine makes it
    # is not this test's to say (the pytest timeout bounds it).
    assert 0.97 * 600 / 100 <= stats.wall_s
    # The ECU ticked every 10 ms of simulated time; the 100 ms event every tenth tick.
    fast = [e for e in slave.events if e[0] == EVENT_10MS]
    slow = [e for e in slave.events if e[0] == EVENT_100MS]
    assert len(fast) == len(ecu["10ms"]) and len(slow) == len(ecu["100ms"])
    assert np.all(np.diff([e[1] for e in fast]) == 10_000_000)
    # What the slave read at each tick is the raster sample of that tick.
    np.testing.assert_allclose([e[2] for e in fast], ecu["10ms"].values[:, 0], rtol=1e-6)
    assert slave.resets == 1


def test_stop_ends_a_backlog_burst(short_run):
    """A publisher far behind (a starved machine; here a speedup that makes the whole run due at once)
    sends its backlog in one go: a stop (SIGTERM in ``daq simulate``) must end it, not wait for it."""
    frames = broadcast_frames(short_run)
    channel = f"burst-{os.getpid()}"
    stop = threading.Event()
    with can.Bus(interface="virtual", channel=channel) as tx, can.Bus(interface="virtual", channel=channel) as rx:
        def stop_after_100() -> None:
            for _ in range(100):
                rx.recv(10)
            stop.set()

        watcher = threading.Thread(target=stop_after_100)
        watcher.start()
        stats = Publisher(frames, ecu_samples(short_run), tx, speedup=1e9, memory=EcuMemory()).run(stop=stop)
        watcher.join()
    assert 100 <= stats.frames_sent < len(frames) // 2


def test_key_on_after_the_soak_resets_the_ecu():
    run = simulate(SimConfig(soak_s=30.0))
    ecu = ecu_samples(run)
    memory = EcuMemory()
    slave = RecordingSlave(memory)
    frames = broadcast_frames(run).take(slice(0, 0))
    with can.Bus(interface="virtual", channel=f"soak-{os.getpid()}") as tx:
        Publisher(frames, ecu, tx, speedup=5000.0, memory=memory, slaves=[slave]).run()
    assert slave.resets == 2               # power-up for phase 1, again for phase 3
    ecu_times = np.array([e[1] for e in slave.events if e[0] == EVENT_10MS])
    assert (np.diff(ecu_times) < 0).sum() == 1   # the ECU clock restarts once, at the second key-on


def _multicast_listener(group: str, port: int):
    """A plain UDP socket in the group: counting datagrams keeps up where a per-message can.Message can't."""
    import socket
    import struct

    from daq.sources.can.socket_drain import enlarge_receive_buffer

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    # past rmem_max where allowed, as the recorder asks: with the default cap (4 MB here) a busy neighbour
    # test stalled this loop long enough to lose 10,779 of 192,000 datagrams once in CI
    enlarge_receive_buffer(sock, 64 * 1024 * 1024)
    sock.bind(("", port))
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, struct.pack("4sl", socket.inet_aton(group),
                                                                              socket.INADDR_ANY))
    sock.settimeout(1.0)
    return sock


@pytest.mark.slow
def test_simulate_as_its_own_process_on_udp_multicast():
    from can.interfaces.udp_multicast.utils import unpack_message

    group = "239.74.163.7"
    sock = _multicast_listener(group, 0)  # a port of its own: another test's bus on it would cross-talk
    port = sock.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "us06", "--interface",
                             "udp_multicast", "--channel", group, "--speedup", "50", "--quiet"],
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "CAN_CONFIG": json.dumps({"port": port})})
    datagrams = []
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        try:
            datagrams.append(sock.recv(256))
        except TimeoutError:
            if proc.poll() is not None:
                break
    sock.close()
    assert proc.wait(30) == 0, proc.stderr.read()
    expected = broadcast_frames(simulate(SimConfig(cycle="us06")))
    assert len(datagrams) == len(expected)
    sample = [unpack_message(d) for d in datagrams[::1000]]
    assert [m.arbitration_id for m in sample] == list(expected.arbitration_id[::1000])
    assert [bytes(m.data) for m in sample] == [expected.data[i, :8].tobytes() for i in range(0, len(expected), 1000)]


def test_cli_rejects_bad_options_in_one_line():
    for args, message in ((["--effects", "nope"], "unknown effect"), (["--speedup", "0", "--out", "x.mcap"], "speedup"),
                          (["--start-delay", "-1", "--out", "x.mcap"], "start-delay"),
                          ([], "give --out")):
        proc = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", *args], capture_output=True, text=True)
        assert proc.returncode == 3
        assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
        assert "Traceback" not in proc.stderr


def test_cli_writes_a_run_file_with_its_truth(tmp_path):
    out = tmp_path / "run.mcap"
    proc = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "ftp75", "--out", str(out),
                           "--quiet"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    from coldphase.runfile import read_run
    data = read_run(out)
    assert data.complete and len(data.frames) == 605_680
    assert data.metadata["test"]["bags"]["phase3_fuel_g"] > 200
    assert (tmp_path / "run.truth.json").exists() and (tmp_path / "run.test.toml").exists()


def test_progress_in_a_log_is_plain_lines_a_few_seconds_apart(free_udp_port):
    """stderr redirected (a log, CI): lines, not one line of carriage returns; the last one at 100 %."""
    started = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "us06", "--interface",
                           "udp_multicast", "--channel", "239.74.163.9", "--speedup", "100"],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "CAN_CONFIG": json.dumps({"port": free_udp_port()})})
    wall_s = time.monotonic() - started
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if "publishing" in line]
    assert 1 <= len(lines) <= wall_s / 5 + 2 and "100.0 %" in lines[-1]
    assert proc.stderr.splitlines()[-1].startswith("sent 192000 frames")


def test_an_existing_out_is_kept_unless_force(tmp_path):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"a recording someone made")
    proc = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "us06", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3 and "exists: give --force" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and out.read_bytes() == b"a recording someone made"
    proc = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "us06", "--out", str(out),
                           "--force", "--quiet"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "" and out.stat().st_size > 100_000
