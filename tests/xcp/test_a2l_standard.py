"""A2Ls written to the standard XCP_104.aml (ASAM MCD-1 XCP 1.4): every transport block's layout, with
and without its optional fields, several instances (XCPplus); damaged A2Ls in one line; UTF-8 and
latin-1 text. The AML is the shared one (../shared/xcp-slaves), copied beside the test A2Ls."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

import can
import numpy as np
import pytest
from tests.helpers.xcp_ecu_driver import EcuDriver, values
from tests.helpers.xcplite import require_slaves

from coldphase.errors import BadInputError
from daq.a2l.database import CanTransport, EthTransport, XcpTransports, load_a2l
from daq.experiment import parse_measure_option
from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sources.xcp.source import XcpSource, XcpSourceConfig
from daq.xcp.connection import pyxcp_application

ROOT = Path(__file__).resolve().parents[2]
STANDARD = ROOT / "tests" / "xcp" / "a2l_standard"
EXT = 1 << 31
EXPECTED = {
    "xcp_on_can": XcpTransports(can=(CanTransport(0x7E0, 0x7E8, 0x100, 500_000),)),
    "xcp_on_can_full": XcpTransports(can=(CanTransport(EXT | 0x18F00, EXT | 0x18F01, EXT | 0x100, 500_000, fd=True,
                                                       max_dlc_required=True),)),
    "xcp_on_can_bare": XcpTransports(can=(CanTransport(),)),
    "xcp_on_eth": XcpTransports(eth=(EthTransport("udp", 5555, "ecu.example"),
                                     EthTransport("tcp", 5556, "192.168.10.5"))),
    "xcp_on_eth_bare": XcpTransports(eth=(EthTransport("udp", 5555), EthTransport("tcp", 5556, "::1"))),
    "xcpplus": XcpTransports(can=(CanTransport(0x600, 0x601, None, 1_000_000, instance="CAN1"),
                                  CanTransport(0x610, 0x611, None, 500_000, instance="CAN2")),
                             eth=(EthTransport("udp", 5555, "10.0.0.1", "ETH_A"),
                                  EthTransport("udp", 5565, "10.0.0.2", "ETH_B"))),
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """The test A2Ls with the standard AML beside them."""
    shared = require_slaves()
    here = tmp_path_factory.mktemp("standard")
    for a2l in STANDARD.glob("*.a2l"):
        shutil.copy(a2l, here / a2l.name)
    shutil.copy(shared / "XCP_104.aml", here / "XCP_104.aml")
    return here


def daq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "daq.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_standard_transport_layout(folder: Path, name: str) -> None:
    a2l = load_a2l(folder / f"{name}.a2l")
    assert a2l.transports == EXPECTED[name]
    assert [e.name for e in a2l.events] == ["task10ms", "task100ms"]  # the common parameters still read


def test_info_lists_every_instance_and_find_reads_utf8(folder: Path) -> None:
    info = daq("a2l", "info", str(folder / "xcpplus.a2l"))
    assert info.returncode == 0, info.stderr
    lines = info.stdout.splitlines()
    assert lines[lines.index("XCP transports:") + 1:] == [
        "  can  master 0x600, slave 0x601, 1000000 bit/s  (CAN1)",
        "  can  master 0x610, slave 0x611, 500000 bit/s  (CAN2)",
        "  udp  10.0.0.1:5555  (ETH_A)", "  udp  10.0.0.2:5565  (ETH_B)"]
    found = daq("a2l", "find", "coolant", "--a2l", str(folder / "xcp_on_can.a2l"))
    assert found.stdout.splitlines()[1].split()[:3] == ["coolant", "UBYTE", "°C"], found.stdout
    latin = folder / "latin1.a2l"  # the same text as ISO 8859-1, as older tools write it
    latin.write_bytes((folder / "xcp_on_can.a2l").read_text(encoding="utf-8").encode("latin-1"))
    a2l = load_a2l(latin)
    assert a2l.measurement("coolant").unit == "°C"
    assert a2l.db.execute("SELECT \"longIdentifier\" FROM measurement WHERE name = 'coolant'").fetchone() == (
        "Kühlmitteltemperatur in °C",)


def test_xcp_on_can_uses_the_a2ls_ids(folder: Path) -> None:
    app = pyxcp_application(load_a2l(folder / "xcp_on_can_full.a2l"), "can", None, None, 1.0)
    can_config = app.transport.can
    assert (can_config.can_id_master, can_config.can_id_slave, can_config.can_id_broadcast) == (
        EXT | 0x18F00, EXT | 0x18F01, EXT | 0x100)
    assert can_config.fd and can_config.max_dlc_required
    with pytest.raises(BadInputError, match="xcp_on_can_bare.a2l: its XCP_ON_CAN has no CAN_ID_MASTER"):
        pyxcp_application(load_a2l(folder / "xcp_on_can_bare.a2l"), "can", None, None, 1.0)
    with pytest.raises(BadInputError, match="has XCP_ON_UDP_IP without an address: give --xcp-host"):
        pyxcp_application(load_a2l(folder / "xcp_on_eth_bare.a2l"), "udp", None, None, 1.0)
    eth = pyxcp_application(load_a2l(folder / "xcp_on_eth_bare.a2l"), "tcp", None, None, 1.0).transport.eth
    assert (eth.host, eth.port, eth.protocol, eth.ipv6) == ("::1", 5556, "TCP", True)


def _standard_sim_a2l(folder: Path) -> Path:
    """The simulated ECU's A2L on the standard AML, with a standard XCP_ON_CAN on ids of its own."""
    text = generate_a2l()
    text = text[:text.index("/begin A2ML")] + '/include "XCP_104.aml"' + text[text.index("/end A2ML") + 9:]
    first, last = text.index("/begin XCP_ON_CAN"), text.index("/end XCP_ON_TCP_IP") + len("/end XCP_ON_TCP_IP")
    block = "/begin XCP_ON_CAN 0x0104 CAN_ID_BROADCAST 0x100 CAN_ID_MASTER 0x7E0 CAN_ID_SLAVE 0x7E8 /end XCP_ON_CAN"
    path = folder / "sim_standard.a2l"
    path.write_text(text[:first] + block + text[last:])
    return path


def test_recording_over_xcp_on_can_on_the_a2ls_ids(folder: Path) -> None:
    a2l = load_a2l(_standard_sim_a2l(folder))
    channel = f"xcp-{uuid.uuid4()}"
    bus = can.Bus(interface="virtual", channel=channel)
    memory = EcuMemory()
    slave = XcpSlave(memory, generate_a2l())
    slave.serve_can(bus, rx_id=0x7E0, tx_id=0x7E8)  # answers only the ids this A2L declares
    items: list = []
    source = XcpSource(XcpSourceConfig(a2l, "can", parse_measure_option("IgnAngleAct,ExhValveOpen@10ms"),
                                       can_channel=channel, command_timeout_s=1.0, time_scale=2))
    try:
        source.start(items.append)
        driver = EcuDriver(slave, memory, 2).start()
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and sum(getattr(i, "raster", "") == "10ms" for i in items) < 3:
            time.sleep(0.05)
        driver.stop()
        source.stop()
    finally:
        slave.close()
        bus.shutdown()
    batches = [i for i in items if getattr(i, "raster", "") == "10ms" and hasattr(i, "values")]
    assert batches, "no DAQ sample over XCP on CAN"
    ticks = np.concatenate([b.values[:, b.names.index("ExhValveOpen")] for b in batches]).astype(int)
    angles = np.concatenate([b.values[:, b.names.index("IgnAngleAct")] for b in batches])
    np.testing.assert_array_equal(angles, np.float32([values(k)["IgnAngleAct"] for k in ticks]))


def _damage(folder: Path, name: str, old: str, new: str) -> Path:
    text = (folder / "xcp_on_can.a2l").read_text(encoding="utf-8")
    assert old in text
    path = folder / name
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(("name", "old", "new", "line", "reason"), [
    ("no_end.a2l", "/begin IF_DATA XCP /begin DAQ_EVENT FIXED_EVENT_LIST EVENT 0x0 /end DAQ_EVENT /end IF_DATA\n"
     "    /end MEASUREMENT",
     "/begin IF_DATA XCP /begin DAQ_EVENT FIXED_EVENT_LIST EVENT 0x0 /end DAQ_EVENT /end IF_DATA",
     7, "MEASUREMENT coolant has no /end MEASUREMENT before the /begin MEASUREMENT rpm on line 10"),
    ("open_quote.a2l", '"engine speed"', '"engine speed', 11,
     "the string opened here runs on to line 23: a closing quote is missing"),
])
def test_a_damaged_a2l_is_one_line_with_its_line_every_time(folder: Path, name, old, new, line, reason) -> None:
    path = _damage(folder, name, old, new)
    for _ in range(2):  # the second run must not read a partial parse from the cache
        result = daq("a2l", "info", str(path))
        assert result.returncode == 3 and result.stdout == "", result.stdout
        assert result.stderr == f"daq: error: {path}:{line}: damaged A2L: {reason}\n"
    record = daq("record", "--a2l", str(path), "--xcp", "udp", "--xcp-host", "127.0.0.1", "--xcp-port", "9",
                 "--measure", "coolant", "--out", str(folder / "never.mcap"))
    assert record.returncode == 3 and record.stderr == f"daq: error: {path}:{line}: damaged A2L: {reason}\n"
    assert not (folder / "never.mcap").exists()


def test_an_event_outside_the_fixed_event_list_is_refused_before_connecting(folder: Path) -> None:
    from daq.sources.xcp.plan import plan_lists

    a2l = load_a2l(folder / "xcp_on_can.a2l")
    assert (a2l.fixed_events("coolant"), a2l.fixed_events("rpm")) == ((0,), ())  # rpm: a DEFAULT_EVENT_LIST only
    planned = plan_lists(a2l, parse_measure_option("coolant") + parse_measure_option("rpm@task10ms"))
    assert [(p.event.name, [m.name for m in p.measurements]) for p in planned] == [("task10ms", ["coolant", "rpm"])]
    with pytest.raises(BadInputError, match=r"^coolant can only be measured at task10ms \(xcp_on_can.a2l's "
                                            r"FIXED_EVENT_LIST\), not at task100ms: measure coolant@task10ms$"):
        plan_lists(a2l, parse_measure_option("coolant@task100ms"))


def test_a_missing_include_names_its_line(tmp_path: Path) -> None:
    shutil.copy(STANDARD / "xcp_on_can.a2l", tmp_path / "alone.a2l")  # no XCP_104.aml beside it
    result = daq("a2l", "info", str(tmp_path / "alone.a2l"))
    assert result.returncode == 3
    assert result.stderr == f"daq: error: {tmp_path / 'alone.a2l'}:4: the A2L includes 'XCP_104.aml', which is not " \
                            f"in {tmp_path}: put it beside the A2L\n"
