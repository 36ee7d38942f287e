"""Seed & key: a slave that locks DAQ and CAL/PAG at each CONNECT, as a production ECU does, unlocked by pyxcp's
GET_SEED / UNLOCK with ``--xcp-seed-key`` (daq/xcp/seed_key.py); the slave's side in
daq/sim/ecu/xcp_slave/seed_key.py. XCPlite leaves seed & key out (its GET_SEED sits under #if 0), so the
simulated ECU is the only slave here that locks."""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from coldphase.errors import BadInputError, DeviceError
from daq.calibration.client import CalibrationClient, Endpoint
from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sim.ecu.xcp_slave.clock import EcuClock
from daq.sim.ecu.xcp_slave.errors import ERR_ACCESS_LOCKED
from daq.sim.ecu.xcp_slave.protocol import RESOURCE_CAL_PAG, RESOURCE_DAQ, ProtocolSession, SessionLimits
from daq.sim.ecu.xcp_slave.seed_key import key
from tests.xcp.conftest import SHIPPED_A2L, Ecu
from tests.xcp.test_xcp_source import MEASURES, record

KEY = "daq.sim.ecu.xcp_slave.seed_key:key"
LOCKED = RESOURCE_DAQ | RESOURCE_CAL_PAG


def wrong_key(resource: int, seed: bytes) -> bytes:
    return bytes(len(seed))


def _session() -> ProtocolSession:
    return ProtocolSession(EcuMemory(), generate_a2l(), EcuClock(), SessionLimits(255, 1468, locked=LOCKED))


def test_the_slave_locks_at_connect_and_unlocks_with_the_key_only():
    session = _session()
    session.handle(bytes((0xFF, 0)))  # CONNECT
    assert session.handle(bytes((0xFD,)))[0][2] == LOCKED  # GET_STATUS: the protection status
    assert session.handle(bytes((0xD6,))) == [bytes((0xFE, ERR_ACCESS_LOCKED))]  # FREE_DAQ while locked
    answer = session.handle(bytes((0xF8, 0, RESOURCE_DAQ)))[0]  # GET_SEED
    seed = answer[2:2 + answer[1]]
    assert answer[1] == 4 and session.handle(bytes((0xF7, 4)) + key(RESOURCE_DAQ, seed)) == [bytes((0xFF, 0x01))]
    assert session.handle(bytes((0xD6,))) == [bytes((0xFF,))]  # DAQ free now; CAL/PAG still locked
    assert session.handle(bytes((0xF8, 0, RESOURCE_DAQ)))[0][1] == 0  # an unlocked resource has no seed
    session.handle(bytes((0xF8, 0, RESOURCE_CAL_PAG)))
    assert session.handle(bytes((0xF7, 4, 0, 0, 0, 0))) == [bytes((0xFE, ERR_ACCESS_LOCKED))]  # a wrong key
    assert session.handle(bytes((0xFD,))) == []  # ... ends the session
    session.handle(bytes((0xFF, 0)))
    assert session.handle(bytes((0xFD,)))[0][2] == LOCKED  # and the next CONNECT locks both again
    assert struct.unpack("<B", session.handle(bytes((0xF7, 4, 1, 2, 3, 4)))[0][1:2]) == (ERR_ACCESS_LOCKED,)


@pytest.fixture
def locked_ecu():
    memory = EcuMemory()
    slave = XcpSlave(memory, generate_a2l(), locked=LOCKED)
    yield Ecu(memory, slave, "udp", slave.serve_udp("127.0.0.1", 0), None)
    slave.close()


def _write(ecu: Ecu, a2l_db, seed_key: str | None) -> None:
    endpoint = Endpoint("udp", "127.0.0.1", ecu.port, timeout_s=0.5, seed_key=seed_key)
    with CalibrationClient(a2l_db, endpoint) as client:
        client.write(client.characteristic("CatHeatRetard"), 14.0)


def test_calibration_unlocks_cal_pag_with_the_key_and_says_what_is_missing_without(locked_ecu, a2l_db):
    with pytest.raises(DeviceError, match="locks calpag behind seed & key: give --xcp-seed-key"):
        _write(locked_ecu, a2l_db, None)
    with pytest.raises(DeviceError, match="did not unlock calpag with --xcp-seed-key"):
        _write(locked_ecu, a2l_db, "tests.xcp.test_xcp_seed_key:wrong_key")
    _write(locked_ecu, a2l_db, KEY)
    with CalibrationClient(a2l_db, Endpoint("udp", "127.0.0.1", locked_ecu.port, timeout_s=0.5)) as client:
        assert float(client.read(client.characteristic("CatHeatRetard"))) == pytest.approx(14.0)  # UPLOAD: no key


def test_a_recording_unlocks_daq_with_the_key(locked_ecu, a2l_db):
    sink, source, _ = record(locked_ecu, a2l_db, ticks=200, speedup=10, seed_key=KEY)
    assert len(sink.signals("10ms")) >= 200 and source.reconnects == 0


def test_a_seed_key_option_that_names_nothing_is_one_line(a2l_db, tmp_path: Path):
    done = subprocess.run([sys.executable, "-m", "daq.cli", "calibrate", "--a2l", str(SHIPPED_A2L), "--xcp", "udp",
                           "--xcp-port", "1", "--get", "CatHeatRetard", "--xcp-seed-key", str(tmp_path / "ecu.dll")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 3 and done.stderr.count("\n") == 1 and "ecu.dll: no such library" in done.stderr
    from daq.sources.xcp.source import XcpSource, XcpSourceConfig

    with pytest.raises(BadInputError, match="give the ECU's seed & key library"):
        XcpSource(XcpSourceConfig(a2l_db, "udp", MEASURES, seed_key="no_function_named"))
    (tmp_path / "broken_key.py").write_text("def key(resource, seed)\n")  # the user's own module, mistyped
    sys.path.insert(0, str(tmp_path))
    try:
        with pytest.raises(BadInputError, match="broken_key:key'.*SyntaxError"):
            XcpSource(XcpSourceConfig(a2l_db, "udp", MEASURES, seed_key="broken_key:key"))
    finally:
        sys.path.remove(str(tmp_path))


# ASAM's seed & key library interface, as an ECU supplier ships it for INCA and CANape, with the simulated ECU's
# algorithm (seed_key.key): compiled here, so pyxcp loads a real shared library through its own loader.
SUPPLIER_LIBRARY = r"""
#include <stdint.h>
uint32_t XCP_ComputeKeyFromSeed(uint8_t privilege, uint8_t seed_length, const uint8_t *seed,
                                uint8_t *key_length, uint8_t *key) {
    if (*key_length < seed_length) return 1;
    for (uint8_t k = 0; k < seed_length; k++) key[k] = (uint8_t)((seed[k] ^ 0x5A) + privilege + k);
    *key_length = seed_length;
    return 0;
}
"""


def test_a_suppliers_seed_key_library_unlocks_as_the_function_does(locked_ecu, a2l_db, tmp_path: Path):
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler to build the stand-in seed & key library")
    source = tmp_path / "seed_key.c"
    source.write_text(SUPPLIER_LIBRARY)
    library = tmp_path / "libseedkey.so"
    subprocess.run([compiler, "-shared", "-fPIC", "-o", str(library), str(source)], check=True, timeout=60)
    _write(locked_ecu, a2l_db, str(library))
    sink, _, _ = record(locked_ecu, a2l_db, ticks=100, speedup=10, seed_key=str(library))
    assert len(sink.signals("10ms")) >= 100
