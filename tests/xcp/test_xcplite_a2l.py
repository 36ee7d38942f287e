"""The A2L layer against Vector's XCPlite slave (a real subprocess, ../shared/xcp-slaves): its own A2Ls
on the standard XCP_104.aml, with and without a transport block, read by ``daq a2l info/find``, and
``daq record`` / ``daq calibrate`` reaching the slave through the A2L's transport block alone."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from tests.helpers.xcplite import A2L_NAMES, PORTS, require_slaves, running_slave

from coldphase.runfile import read_run

pytestmark = pytest.mark.xdist_group("xcplite")
ROOT = Path(__file__).resolve().parents[2]
UDP_BLOCK = f'/begin XCP_ON_UDP_IP\n  0x104 {PORTS["udp"]} ADDRESS "127.0.0.1"\n/end XCP_ON_UDP_IP\n'


def daq(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "daq.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def with_udp_block(folder: Path) -> Path:
    """hello_xcp_200.a2l with the standard XCP_ON_UDP_IP block the slave's A2L leaves out."""
    text = (folder / A2L_NAMES["udp"]).read_text(encoding="utf-8")
    last = text.rindex("/end IF_DATA")
    path = folder / "hello_xcp_udp_block.a2l"
    path.write_text(text[:last] + UDP_BLOCK + text[last:], encoding="utf-8")
    return path


def test_info_and_find_on_both_shared_a2ls(tmp_path: Path) -> None:
    shared = require_slaves()
    for name in A2L_NAMES.values():
        shutil.copy(shared / name, tmp_path / name)
    shutil.copy(shared / "XCP_104.aml", tmp_path / "XCP_104.aml")
    transports = {}
    for transport, name in A2L_NAMES.items():
        info = daq("a2l", "info", str(tmp_path / name))
        assert info.returncode == 0 and "Traceback" not in info.stderr, info.stderr
        lines = info.stdout.splitlines()
        assert lines[0].endswith("9 MEASUREMENTs, 0 INSTANCEs, 3 CHARACTERISTICs, 2 COMPU_METHODs")
        transports[transport] = lines[lines.index("XCP transports:") + 1:]
        found = daq("a2l", "find", "temperature", "--a2l", str(tmp_path / name))
        assert [row.split()[:3] for row in found.stdout.splitlines()[1:]] == [
            ["inside_temperature", "UBYTE", "C"], ["outside_temperature", "UBYTE", "C"]]
    assert transports == {"udp": ["  none (give --xcp-host and --xcp-port)"], "tcp": ["  tcp  127.0.0.1:25558"]}
    from daq.a2l.database import load_a2l  # the UTF-8 text as written, not "Â°C"

    db = load_a2l(tmp_path / A2L_NAMES["tcp"]).db
    assert db.execute("SELECT \"longIdentifier\" FROM measurement WHERE name = 'inside_temperature'").fetchone() == (
        "Temperature in °C read from inside sensor",)


@pytest.mark.parametrize("transport", ["udp", "tcp"])
def test_record_and_calibrate_through_the_a2ls_transport_block(tmp_path: Path, transport: str) -> None:
    with running_slave(transport, tmp_path / "slave") as slave:
        a2l = with_udp_block(slave.folder) if transport == "udp" else slave.a2l
        out = tmp_path / "run.mcap"
        record = daq("record", "--a2l", str(a2l), "--xcp", transport, "--measure", "counter,global_counter",
                     "--out", str(out), "--duration", "3", "--quiet")  # no --xcp-host/--xcp-port: the A2L's
        assert record.returncode == 0 and "Traceback" not in record.stderr, record.stderr
        calibrate = daq("calibrate", "--a2l", str(a2l), "--xcp", transport, "--get", "params.counter_max")
        assert calibrate.returncode == 0, calibrate.stderr
        assert calibrate.stdout.split() == ["params.counter_max", "=", "1024"]
    batch = read_run(out).signals["mainloop"]
    counter, running = (batch.values[:, batch.names.index(n)] for n in ("counter", "global_counter"))
    assert len(counter) > 100 and counter.max() <= 1024  # the slave's counter wraps after params.counter_max
    steps = np.diff(counter)
    assert (steps < 0).any() and np.all(np.diff(running) > 0)  # it wrapped at least once; samples in order


def test_an_event_the_a2l_does_not_allow(tmp_path: Path) -> None:
    """FIXED_EVENT_LIST: refused before connecting; without it, the slave's refusal named as one."""
    with running_slave("udp", tmp_path / "slave") as slave:
        a2l = with_udp_block(slave.folder)
        refused = daq("record", "--a2l", str(a2l), "--xcp", "udp", "--measure", "counter@calc_power",
                      "--out", str(tmp_path / "a.mcap"))
        assert refused.returncode == 3, refused.stderr
        assert refused.stderr == ("daq: error: counter can only be measured at mainloop (hello_xcp_udp_block.a2l's "
                                  "FIXED_EVENT_LIST), not at calc_power: measure counter@mainloop\n")
        free = slave.folder / "no_fixed_events.a2l"  # the same A2L with the events merely a default
        free.write_text(a2l.read_text(encoding="utf-8").replace(
            "FIXED_EVENT_LIST EVENT 0x1", "VARIABLE /begin DEFAULT_EVENT_LIST EVENT 0x1 /end DEFAULT_EVENT_LIST"),
            encoding="utf-8")
        answered = daq("record", "--a2l", str(free), "--xcp", "udp", "--measure", "counter@calc_power",
                       "--out", str(tmp_path / "b.mcap"))
    assert answered.returncode == 4, answered.stderr
    assert answered.stderr.startswith(f"daq: error: the XCP slave on UDP 127.0.0.1:{PORTS['udp']} answered and "
                                      f"refused SET_DAQ_LIST_MODE with ERR_DAQ_CONFIG"), answered.stderr
    assert answered.stderr.count("\n") == 1


def test_an_a2l_of_the_other_byte_order_is_refused_at_connect(tmp_path: Path) -> None:
    """XCPlite answers CONNECT with Intel byte order; an A2L whose MOD_COMMON says MSB_FIRST (another ECU's, or
    a big-endian build's) would have every DAQ value decoded byte-swapped: refused in one line, no file, and the
    same for ``daq calibrate``, before it reads or writes a byte."""
    with running_slave("udp", tmp_path / "slave") as slave:
        a2l = with_udp_block(slave.folder)
        motorola = slave.folder / "motorola.a2l"
        motorola.write_text(a2l.read_text(encoding="utf-8").replace("BYTE_ORDER MSB_LAST", "BYTE_ORDER MSB_FIRST"),
                            encoding="utf-8")
        out = tmp_path / "run.mcap"
        record = daq("record", "--a2l", str(motorola), "--xcp", "udp", "--measure", "counter", "--out", str(out),
                     "--duration", "3", "--quiet")
        calibrate = daq("calibrate", "--a2l", str(motorola), "--xcp", "udp", "--get", "params.counter_max")
    said = ("motorola.a2l says the ECU stores its data MSB_FIRST (Motorola, MOD_COMMON BYTE_ORDER), the XCP slave "
            f"on UDP 127.0.0.1:{PORTS['udp']} answered CONNECT with MSB_LAST (Intel): every value would be read "
            "byte-swapped; is the A2L this ECU's?")
    assert (record.returncode, record.stderr) == (3, f"daq: error: {said}\n")
    assert not out.exists()
    assert (calibrate.returncode, calibrate.stderr, calibrate.stdout) == (3, f"daq: error: {said}\n", "")
