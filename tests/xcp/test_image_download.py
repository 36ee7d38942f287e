"""An image written offline, downloaded to the simulated ECU's working page (BUILD_CHECKSUM over the segment),
read back from the ECU, compared with ``--diff`` (none, then exactly the one parameter changed after), and
uploaded back into an image: the round trip image -> ECU -> image; the EPK of the A2L, the image and the
ECU checked, a mismatch refused in one line naming the three."""

from __future__ import annotations

import pytest

from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.calibration import EPK_TEXT
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from tests.helpers.paths import REPO
from tests.helpers.processes import daq

A2L, IMAGE = REPO / "dbc" / "ecu.a2l", REPO / "dbc" / "ecu.hex"


@pytest.fixture
def ecu():
    s = XcpSlave(EcuMemory(), generate_a2l())
    port = s.serve_udp("127.0.0.1", 0)
    yield s, ["--xcp", "udp", "--xcp-host", "127.0.0.1", "--xcp-port", str(port)]
    s.close()


def _calibrate(*args: str):
    return daq("calibrate", "--a2l", str(A2L), *args)


def test_offline_image_downloaded_read_back_diffed_and_uploaded(ecu, tmp_path):
    slave, xcp = ecu
    off = tmp_path / "heating-off.hex"
    done = _calibrate("--image", str(IMAGE), "--set", "CatHeatEnable=0", "--set", "CatHeatRetard=12", "--out", str(off))
    assert done.returncode == 0, done.stderr

    down = _calibrate(*xcp, "--download", str(off), "--get", "CatHeatEnable,CatHeatRetard")
    assert down.returncode == 0, down.stderr
    assert "downloaded segment EcuCal (64 bytes at 0x00410000) to the working page: BUILD_CHECKSUM XCP_CRC_32" \
        in down.stderr
    assert down.stdout.splitlines() == ["CatHeatEnable = 0 -", "CatHeatRetard = 12 deg"]
    assert slave.calibration.values()["CatHeatEnable"] == 0 and slave.calibration.values()["CatHeatRetard"] == 12
    assert slave.calibration.ecu_page == slave.calibration.xcp_page == 1  # the working page

    same = _calibrate(*xcp, "--diff", str(off), "ecu")
    assert same.returncode == 0 and same.stdout == "", same.stderr
    assert "no difference in 11 parameters" in same.stderr

    changed = _calibrate(*xcp, "--set", "CatHeatEvoAdvance=5")
    assert changed.returncode == 0, changed.stderr
    one = _calibrate(*xcp, "--diff", str(off), "ecu")
    assert one.returncode == 1, one.stderr
    assert one.stdout.splitlines() == ["CatHeatEvoAdvance: A 12, B 5, B - A -7 deg"]
    assert "1 of 11 parameters differ" in one.stderr

    back = tmp_path / "back.s19"
    up = _calibrate(*xcp, "--upload-image", str(back))
    assert up.returncode == 0, up.stderr
    assert f"uploaded {64 + len(EPK_TEXT)} bytes of the working page into" in up.stderr
    again = _calibrate("--diff", str(back), str(off))
    assert again.returncode == 1 and again.stdout.splitlines() == ["CatHeatEvoAdvance: A 5, B 12, B - A 7 deg"]
    epk = _calibrate("--image", str(back), "--get", "CatHeatEvoAdvance")
    assert epk.returncode == 0 and epk.stdout.strip() == "CatHeatEvoAdvance = 5 deg", epk.stderr  # EPK kept


def test_an_image_of_another_version_is_refused_before_a_byte_is_sent(ecu, tmp_path):
    slave, xcp = ecu
    newer = tmp_path / "ecu-1.1.a2l"
    newer.write_text(generate_a2l().replace(f'EPK "{EPK_TEXT}"', 'EPK "coldphase ECU cal 1.1"'), encoding="latin-1")
    image = tmp_path / "newer.hex"
    made = daq("calibrate", "--a2l", str(newer), "--image", str(IMAGE), "--force", "--set", "CatHeatEnable=0",
               "--out", str(image))
    assert made.returncode == 0, made.stderr
    before = slave.calibration.values()
    refused = daq("calibrate", "--a2l", str(newer), *xcp, "--download", str(image))
    assert refused.returncode == 3 and refused.stderr.count("\n") == 1, refused.stderr
    assert (f"EPK mismatch at 0x00410100: ecu-1.1.a2l says 'coldphase ECU cal 1.1', image newer.hex holds "
            f"'{EPK_TEXT}', the ECU (UDP 127.0.0.1:") in refused.stderr
    assert f"holds '{EPK_TEXT}': refused (give --force to go on anyway)" in refused.stderr
    assert slave.calibration.values() == before
    set_refused = daq("calibrate", "--a2l", str(newer), *xcp, "--set", "CatHeatEnable=0")
    assert set_refused.returncode == 3 and "EPK mismatch" in set_refused.stderr
    assert slave.calibration.values() == before


def test_a_bigger_segment_lands_byte_for_byte(tmp_path):
    """4 kB of varied bytes past the car's own data: more than one DOWNLOAD's 253 bytes per call (pyxcp's
    block of 255 would lose all but its tail), checked by BUILD_CHECKSUM and uploaded back the same."""
    import bincopy

    from daq.sim.ecu.calibration import CAL_BASE, CAL_SIZE, EPK_ADDRESS, reference_image
    from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages

    size = 0x1000
    a2l = tmp_path / "ecu-4k.a2l"
    a2l.write_text(generate_a2l().replace(f"0x{CAL_BASE:08X} 0x{CAL_SIZE:X}", f"0x{CAL_BASE:08X} 0x{size:X}"),
                   encoding="latin-1")
    data = bytearray(reference_image() + bytes((7 * i + 3) % 251 for i in range(size - CAL_SIZE)))
    data[EPK_ADDRESS - CAL_BASE:EPK_ADDRESS - CAL_BASE + len(EPK_TEXT)] = EPK_TEXT.encode()
    image = bincopy.BinFile()
    image.add_binary(bytes(data), CAL_BASE)
    (tmp_path / "4k.hex").write_text(image.as_ihex())
    reference = bytearray(size)
    reference[:CAL_SIZE] = reference_image()
    reference[EPK_ADDRESS - CAL_BASE:EPK_ADDRESS - CAL_BASE + len(EPK_TEXT)] = EPK_TEXT.encode()
    slave = XcpSlave(EcuMemory(), generate_a2l(), CalibrationPages(bytes(reference)))
    xcp = ["--xcp", "udp", "--xcp-host", "127.0.0.1", "--xcp-port", str(slave.serve_udp("127.0.0.1", 0))]
    try:
        done = daq("calibrate", "--a2l", str(a2l), *xcp, "--download", str(tmp_path / "4k.hex"),
                   "--upload-image", str(tmp_path / "back.bin"))
        assert done.returncode == 0, done.stderr
        assert slave.calibration.read(CAL_BASE, size) == bytes(data)
        assert (tmp_path / "back.bin").read_bytes() == bytes(data)  # a binary image from its lowest address
    finally:
        slave.close()
