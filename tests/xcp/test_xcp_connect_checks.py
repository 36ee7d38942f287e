"""What the slave's CONNECT answer says, checked before anything is read (daq/xcp/connection.check_slave), with
the project's own slave (Intel, byte-addressed unless told otherwise) over UDP. Its memory addressed in words is
refused (pyxcp counts in bytes). The A2L's byte order against the slave's: an A2L that says MSB_FIRST is refused
by the recorder and by ``daq calibrate`` before any value is read, as is one whose 32-bit values have their
words swapped; one that says MSB_LAST, or nothing, records as before. XCPlite, a slave this project did not
write: tests/xcp/test_xcplite_a2l.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from coldphase.errors import BadInputError, DeviceError
from daq.a2l.database import A2lDatabase, load_a2l
from daq.calibration.client import CalibrationClient, Endpoint
from daq.experiment import parse_measure_option
from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sim.ecu.xcp_slave.protocol import SessionLimits
from daq.sources.xcp.source import XcpSource, XcpSourceConfig
from daq.xcp.connection import check_byte_order

MEASURES = parse_measure_option("LambdaAct")
INTEL = "BYTE_ORDER MSB_LAST"


def a2l_saying(tmp_path: Path, order: str | None) -> A2lDatabase:
    """The simulated ECU's A2L with MOD_COMMON's BYTE_ORDER replaced (None: left out)."""
    text = generate_a2l()
    assert text.count(INTEL) == 1  # MOD_COMMON's; no measurement or parameter has its own
    path = tmp_path / f"ecu_{order or 'none'}.a2l"
    path.write_text(text.replace(INTEL, f"BYTE_ORDER {order}" if order else ""), encoding="utf-8")
    return load_a2l(path)


class Collected(list):
    def __call__(self, item) -> None:
        self.append(item)


@pytest.fixture
def slave_port(request):
    slave = XcpSlave(EcuMemory(), generate_a2l())
    limits = getattr(request, "param", SessionLimits.for_ethernet())
    try:
        yield slave.serve_udp("127.0.0.1", 0, limits=limits)
    finally:
        slave.close()


def refusals(a2l: A2lDatabase, port: int, error: type[Exception]) -> tuple[str, str]:
    """What the recorder's XCP source and ``daq calibrate``'s client each refuse with, not one sample delivered."""
    sink = Collected()
    source = XcpSource(XcpSourceConfig(a2l, "udp", MEASURES, port=port, command_timeout_s=0.5))
    with pytest.raises(error) as recorder:
        source.start(sink)
    assert not any(getattr(item, "raster", None) for item in sink)
    with pytest.raises(error) as calibration:
        with CalibrationClient(a2l, Endpoint("udp", "127.0.0.1", port, timeout_s=0.5)):
            pass
    return str(recorder.value), str(calibration.value)


def test_msb_first_against_an_intel_slave_is_refused_by_the_recorder_and_calibration(tmp_path, slave_port) -> None:
    said = (f"ecu_MSB_FIRST.a2l says the ECU stores its data MSB_FIRST (Motorola, MOD_COMMON BYTE_ORDER), the XCP "
            f"slave on UDP 127.0.0.1:{slave_port} answered CONNECT with MSB_LAST (Intel): every value would be read "
            "byte-swapped; is the A2L this ECU's?")
    assert refusals(a2l_saying(tmp_path, "MSB_FIRST"), slave_port, BadInputError) == (said, said)


@pytest.mark.parametrize("order", ["MSB_LAST", None])
def test_intel_or_unsaid_connects_as_before(tmp_path, slave_port, order: str | None) -> None:
    a2l = a2l_saying(tmp_path, order)
    with CalibrationClient(a2l, Endpoint("udp", "127.0.0.1", slave_port, timeout_s=0.5)) as client:
        assert client.master is not None and client.master.slaveProperties.byteOrder == "INTEL"


def test_a_motorola_slave_matches_msb_first_only(tmp_path) -> None:
    """No slave here answers in Motorola order (ours and XCPlite are Intel), so the check alone, with the
    CONNECT answer's byte order as pyxcp names it."""
    check_byte_order(a2l_saying(tmp_path, "MSB_FIRST"), "MOTOROLA", "UDP 10.0.0.2:5555")
    with pytest.raises(BadInputError, match=r"^ecu_none.a2l says the ECU stores its data MSB_LAST \(Intel, "
                                            r"MOD_COMMON BYTE_ORDER\), the XCP slave on UDP 10.0.0.2:5555 answered "
                                            r"CONNECT with MSB_FIRST \(Motorola\)"):
        check_byte_order(a2l_saying(tmp_path, None), "MOTOROLA", "UDP 10.0.0.2:5555")


def test_words_swapped_is_neither_order(tmp_path) -> None:
    a2l = a2l_saying(tmp_path, "MSB_FIRST_MSW_LAST")
    for slave in ("INTEL", "MOTOROLA"):
        with pytest.raises(BadInputError, match=r"stores its data MSB_FIRST_MSW_LAST \(MOD_COMMON BYTE_ORDER: its "
                                                r"32-bit values' words swapped\)"):
            check_byte_order(a2l, slave, "UDP 10.0.0.2:5555")


@pytest.mark.parametrize("slave_port", [SessionLimits(max_cto=255, max_dto=1468, address_granularity=1)],
                         indirect=True)
def test_a_slave_addressed_in_words_is_refused_by_the_recorder_and_calibration(tmp_path, slave_port) -> None:
    said = (f"the XCP slave on UDP 127.0.0.1:{slave_port} addresses its memory in WORDs (CONNECT's "
            "ADDRESS_GRANULARITY): only byte-addressed slaves are supported (pyxcp counts DAQ entries and uploads "
            "in bytes)")
    assert refusals(a2l_saying(tmp_path, "MSB_LAST"), slave_port, DeviceError) == (said, said)
