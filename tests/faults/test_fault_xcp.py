"""XCP faults seen by the real ``daq record``: the ECU's power cut mid-DAQ while the CAN bus goes on,
and an ECU that answers CONNECT with garbage or with an XCP error packet."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from coldphase.errors import EXIT_DEVICE, EXIT_INTERRUPTED
from coldphase.runfile import read_run
from tests.helpers.faults import BUS, bus_env
from tests.helpers.frames import as_batch, assert_same_frames, mixed
from tests.helpers.net import free_udp_port
from tests.helpers.paths import DBC, REPO
from tests.helpers.processes import daq, one_line_error, start_record, start_sender, stop

pytestmark = pytest.mark.timeout(300)
ECU = (sys.executable, "-m", "tests.helpers.xcp_ecu")  # from the repo root
A2L = REPO / "dbc" / "ecu.a2l"
MEASURE = ("--measure", "IgnAngleAct,IgnAngleMbt,ExhValveOpen@10ms")
# An attempt is a 1 s CONNECT timeout plus 0.5 s spacing: nominally back within 1.5 s and a sample;
# the margin is for a loaded 2-core machine, where the reconnect's CPU time is not ours to control.
RECONNECT_WITHIN_S = 5.0


def _ecu(port: int) -> subprocess.Popen:
    process = subprocess.Popen([*ECU, str(port), "1"], stdout=subprocess.PIPE, text=True,
                               cwd=REPO)
    assert process.stdout.readline().strip() == "serving"
    return process


def test_ecu_power_cut_mid_daq_can_goes_on_and_xcp_comes_back(tmp_path, fault_row):
    env = bus_env()
    port = free_udp_port()
    out = tmp_path / "powercut.mcap"
    ecu = _ecu(port)
    recorder = start_record(out, *BUS, "--dbc", str(DBC), "--a2l", str(A2L), "--xcp", "udp", "--xcp-host",
                            "127.0.0.1", "--xcp-port", str(port), *MEASURE, "--quiet", env=env)
    n = 40_000
    sender = start_sender("mixed", n, BUS[-1], env, rate=5_000)  # 8 s of CAN across the outage
    try:
        time.sleep(2.0)
        ecu.kill()  # power cut: no EV_SESSION_TERMINATED, no answer to anything
        ecu.wait(10)
        cut_ns = time.time_ns()
        time.sleep(3.0)
        ecu = _ecu(port)  # power back
        back_ns = time.time_ns()
        sender.communicate(timeout=120)
        time.sleep(max(2.0, back_ns / 1e9 + RECONNECT_WITHIN_S + 2.0 - time.time()))  # samples after the reconnect
    finally:
        code, err = stop(recorder, signal.SIGTERM)
        ecu.kill()
        ecu.wait(10)
    assert code == EXIT_INTERRUPTED and "Traceback" not in err, err
    run = read_run(out)
    assert run.complete, run.notes
    assert_same_frames(run.frames, as_batch(mixed(n)))  # the CAN recording lost nothing meanwhile
    kinds = [e["kind"] for e in run.events]
    assert "xcp_connection_lost" in kinds, kinds
    fast = run.signals["10ms"]
    t = fast.timestamp_ns
    before, after = t[t < cut_ns], t[t > back_ns]
    assert len(before) > 50 and len(after) > 50
    reconnect_s = (after[0] - back_ns) / 1e9
    assert reconnect_s < RECONNECT_WITHIN_S, reconnect_s
    gaps = [e for e in run.events if e["kind"] == "xcp_gap"]
    assert gaps, kinds
    assert np.all(np.diff(t) > 0)
    fault_row("xcp_power_cut", "XCP ECU power cut mid-DAQ (its process SIGKILLed) for 3 s, then back, "
              "while 40,000 CAN frames arrive", 1,
              "all 40,000 CAN frames; XCP samples before and after, first one < 5 s after the ECU is back",
              "`xcp_connection_lost` and `xcp_gap` events, exit 130 on SIGTERM, file complete")
    print(f"xcp power cut: reconnected {reconnect_s:.2f} s after power back, events {kinds}")


def _fake_ecu(port: int, reply) -> tuple[socket.socket, threading.Thread]:
    server = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    server.bind(("127.0.0.1", port))
    server.settimeout(0.2)

    def serve() -> None:
        while True:
            try:
                data, peer = server.recvfrom(2048)
            except socket.timeout:
                continue
            except OSError:
                return
            server.sendto(reply(data), peer)
    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    return server, thread


def _garbage(rng):
    return lambda request: bytes(rng.integers(0, 256, int(rng.integers(1, 40)), dtype=np.uint8))


def _error_packet(request: bytes) -> bytes:
    ctr = request[2:4] if len(request) >= 4 else b"\0\0"
    return b"\x02\x00" + ctr + b"\xfe\x24"  # XCP on UDP header, then ERR ERR_ACCESS_DENIED


@pytest.mark.parametrize("kind", ["garbage", "error"])
def test_an_ecu_answering_connect_with_garbage_or_an_error_is_one_line(tmp_path, kind, fault_row, measured_rows):
    env = bus_env()
    port = free_udp_port()
    server, _ = _fake_ecu(port, _garbage(np.random.default_rng(5)) if kind == "garbage" else _error_packet)
    out = tmp_path / f"{kind}.mcap"
    try:
        started = time.monotonic()
        done = daq("record", *BUS, "--dbc", str(DBC), "--a2l", str(A2L), "--xcp", "udp", "--xcp-host", "127.0.0.1",
                   "--xcp-port", str(port), *MEASURE, "--out", str(out), "--quiet", env=env, timeout=120)
        took = time.monotonic() - started
    finally:
        server.close()
    assert done.returncode == EXIT_DEVICE, (done.returncode, done.stderr)
    line = one_line_error(done.stderr)
    assert "XCP" in line, line
    assert not out.exists()
    measured_rows.setdefault("_xcp_bad", {})[kind] = line
    if len(measured_rows["_xcp_bad"]) == 2:
        fault_row("xcp_garbage", "XCP ECU answering CONNECT with random bytes, or with ERR_ACCESS_DENIED", 2, "-",
                  "exit 4, one line naming the XCP endpoint, no file")
    print(f"xcp {kind}: {took:.1f} s: {line}")
