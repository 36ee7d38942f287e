"""``daq calibrate --image`` offline, with no ECU: every kind of parameter the A2L layer reads (VALUE,
VAL_BLK, CURVE and MAP on fixed axes, a LINEAR conversion, a uint64, COLUMN_DIR/ROW_DIR, byte order) read
and written by name in physical units into a NEW image (Intel HEX, S-record, binary), the input never
touched; limits refused in one line; the EPK of another A2L version refused; ``--diff`` between images
and parameter files, cell by cell, exit 0 or 1; the simulated ECU's shipped image current."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import bincopy
import numpy as np
import pytest

from daq.calibration.files import read_file
from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.cal_image import image_text
from daq.sim.ecu.calibration import EPK_TEXT
from tests.helpers.paths import REPO
from tests.helpers.processes import daq

FIXTURE = Path(__file__).parent / "fixtures" / "instances.a2l"
SHIPPED_A2L, SHIPPED_IMAGE = REPO / "dbc" / "ecu.a2l", REPO / "dbc" / "ecu.hex"
BASE = 0x80010000
VALUES = {"plain.scalar": 700, "plain.column": [1, 2, 3, 4, 5, 6, 7, 8], "params.table": [1, 2, 3, 4],
          "params.counter_max": 500, "params.flow_rate": 1.25, "params.curve": [10, 20, 30, 40, 50, 60, 70, 80],
          "params.total": 18446744073709551615, "params.listed": [7, 8, 9]}
MAP = [[float(8 * r + c) - 16.5 for c in range(8)] for r in range(4)]  # its 128 bytes overlap the others


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _params_file(path: Path, values: dict) -> Path:
    lines = ["[parameters]"] + [f'"{name}" = {value!r}' for name, value in values.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def blank(tmp_path) -> Path:
    """A binary image of the fixture's segment, all zeros (every parameter's lower limit is 0 or below)."""
    path = tmp_path / "blank.bin"
    path.write_bytes(bytes(0x100))
    return path


def test_every_kind_written_into_a_new_image_and_read_back(tmp_path, blank):
    before = _digest(blank)
    done = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(blank), "--image-base", hex(BASE),
               "--file", str(_params_file(tmp_path / "p.toml", VALUES)), "--out", str(tmp_path / "new.s19"))
    assert done.returncode == 0, done.stderr
    assert _digest(blank) == before  # the input image is never written
    assert "wrote params.flow_rate = 1.25 m3/h (read back)" in done.stderr
    image = bincopy.BinFile(str(tmp_path / "new.s19"))
    assert image.minimum_address == BASE and len(image) == 0x100
    assert image[BASE:BASE + 2] == (500).to_bytes(2, "little")  # params.counter_max, Intel order
    assert image[BASE + 0x64:BASE + 0x6C] == b"\xff" * 8  # params.total: a uint64's upper limit, exact

    mapped = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(blank), "--image-base", hex(BASE), "--file",
                 str(_params_file(tmp_path / "map.toml", {"params.map": MAP})), "--out", str(tmp_path / "map.bin"))
    assert mapped.returncode == 0, mapped.stderr
    cell = np.frombuffer((tmp_path / "map.bin").read_bytes()[0x14:0x14 + 128], dtype="<f4")
    # ROW_DIR over MATRIX 8 4 (x, y): y runs fastest in memory, so cell 1 is x 0, y 1 and cell 4 is x 1, y 0
    assert cell[1] == MAP[1][0] and cell[4] == MAP[0][1]
    got = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(tmp_path / "map.bin"), "--image-base", hex(BASE),
              "--get", "params.map")
    assert got.stdout.strip() == "params.map = " + str(MAP).replace(".0,", ",").replace(".0]", "]")

    saved = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(tmp_path / "new.s19"), "--save",
                str(tmp_path / "back.dcm"), "--get", "params.flow_rate,params.total")
    assert saved.returncode == 0, saved.stderr
    assert saved.stdout.splitlines() == ["params.flow_rate = 1.25 m3/h", "params.total = 18446744073709551615"]
    back = {p.name: p.values.tolist() for p in read_file(tmp_path / "back.dcm")}
    assert {name: back[name] for name in VALUES} == VALUES  # every value exact: halves, integers, a uint64


def test_byte_order_msb_first_is_written_as_motorola(tmp_path, blank):
    a2l = tmp_path / "motorola.a2l"
    a2l.write_text(FIXTURE.read_text().replace("BYTE_ORDER MSB_LAST", "BYTE_ORDER MSB_FIRST"))
    done = daq("calibrate", "--a2l", str(a2l), "--image", str(blank), "--image-base", hex(BASE), "--set",
               "params.counter_max=4660", "--set", "params.flow_rate=1.25", "--out", str(tmp_path / "m.hex"))
    assert done.returncode == 0, done.stderr
    image = bincopy.BinFile(str(tmp_path / "m.hex"))
    assert image[BASE:BASE + 2] == b"\x12\x34"
    got = daq("calibrate", "--a2l", str(a2l), "--image", str(tmp_path / "m.hex"), "--get", "params.counter_max")
    assert got.stdout.strip() == "params.counter_max = 4660"
    intel = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(tmp_path / "m.hex"), "--get", "params.counter_max")
    assert intel.stdout.strip() == "params.counter_max = 13330"  # 0x3412: the same bytes read the other way


@pytest.mark.parametrize("args, code, words", [
    (["--set", "params.curve=[1]", "--out", "{tmp}/x.hex"], 3, "is not a number"),
    (["--set", "plain.scalar=1001", "--out", "{tmp}/x.hex"], 3, "plain.scalar = 1001 is outside its limits [0, 1000]"),
    (["--set", "plain.scalar=1"], 2, "give --out IMAGE"),
    (["--set", "plain.scalar=1", "--out", "{blank}"], 3, "never written in place"),
    (["--get", "plain.scalar", "--image-base", "0x90000000"], 3, "holds no data at 0x80010080+2 (plain.scalar)"),
    (["--get", "plain.scalar", "--xcp", "udp"], 2, "--image is offline"),
    # the command-line sweep: each was taken unsaid, or refused only after "wrote ... (read back)"
    (["--get", ""], 2, "--get needs a parameter name (or 'all')"),
    (["--set", "plain.scalar=1", "--set", "plain.scalar=2", "--out", "{tmp}/x.hex"], 2,
     "--set plain.scalar is given twice"),
    (["--get", "plain.scalar", "--page", "reference"], 2, "--page switches the ECU's page: give --xcp"),
    (["--set", "plain.scalar=1", "--out", "{tmp}/x.xyz"], 3, "--out {tmp}/x.xyz: an image is .hex, .s19/"),
])
def test_refusals_are_one_line_and_write_nothing(tmp_path, blank, args, code, words):
    args = [a.format(tmp=tmp_path, blank=blank) for a in args]
    base = [] if "--image-base" in args else ["--image-base", hex(BASE)]
    done = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(blank), *base, *args)
    assert done.returncode == code, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert words.format(tmp=tmp_path) in done.stderr
    assert not (tmp_path / "x.hex").exists() and not (tmp_path / "x.xyz").exists()
    assert blank.read_bytes() == bytes(0x100)


def test_a_damaged_image_is_one_line(tmp_path):
    bad = tmp_path / "bad.hex"
    bad.write_text(":10000000ZZ\n")
    done = daq("calibrate", "--a2l", str(FIXTURE), "--image", str(bad), "--get", "plain.scalar")
    assert done.returncode == 3 and done.stderr.count("\n") == 1 and "is not a valid ihex image" in done.stderr


def test_a_dos_tools_image_with_crlf_and_a_ctrl_z_after_its_end_record_reads(tmp_path):
    """ETAS's CDF 2.0 demo image ends so (``:00000001FF``, CR LF, then 0x1A): bincopy took the Ctrl-Z for a
    record and the whole image was refused."""
    dos = tmp_path / "dos.hex"
    dos.write_bytes(SHIPPED_IMAGE.read_text().replace("\n", "\r\n").encode() + b"\x1a\r\n")
    got = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(dos), "--get", "CatHeatRetard")
    want = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(SHIPPED_IMAGE), "--get", "CatHeatRetard")
    assert got.returncode == want.returncode == 0, got.stderr
    assert got.stdout == want.stdout and "CatHeatRetard = " in got.stdout


def test_the_shipped_image_is_the_reference_page_and_its_epk():
    assert SHIPPED_IMAGE.read_text() == image_text(), "run: python -m daq.sim.ecu.a2l_gen --image dbc/ecu.hex"
    image = bincopy.BinFile(str(SHIPPED_IMAGE))
    got = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(SHIPPED_IMAGE), "--get", "CatHeatEnable")
    assert got.returncode == 0 and got.stdout.strip() == "CatHeatEnable = 1 -", got.stderr
    assert EPK_TEXT.encode() in bytes(image.as_binary())


def test_an_image_of_another_a2l_version_is_refused_by_its_epk(tmp_path):
    newer = tmp_path / "ecu-1.1.a2l"
    newer.write_text(generate_a2l().replace(f'EPK "{EPK_TEXT}"', 'EPK "coldphase ECU cal 1.1"'), encoding="latin-1")
    args = ["calibrate", "--a2l", str(newer), "--image", str(SHIPPED_IMAGE), "--set", "CatHeatEnable=0",
            "--out", str(tmp_path / "off.hex")]
    refused = daq(*args)
    assert refused.returncode == 3 and refused.stderr.count("\n") == 1, refused.stderr
    assert (f"EPK mismatch at 0x00410100: ecu-1.1.a2l says 'coldphase ECU cal 1.1', image ecu.hex holds "
            f"'{EPK_TEXT}': refused") in refused.stderr
    assert not (tmp_path / "off.hex").exists()
    forced = daq(*args, "--force")
    assert forced.returncode == 0 and "going on (--force)" in forced.stderr


def test_diff_of_images_and_files_cell_by_cell(tmp_path):
    off = tmp_path / "off.hex"
    done = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(SHIPPED_IMAGE), "--set", "CatHeatEnable=0",
               "--set", "WarmUp.SparkByLoad=[[10,12,14,16],[8,10,13,14],[6,8,10,12]]", "--out", str(off),
               "--save", str(tmp_path / "off.toml"))
    assert done.returncode != 0 and "is not a number" in done.stderr  # a map is set from a file, not --set
    _params_file(tmp_path / "map.toml", {"WarmUp.SparkByLoad": [[10, 12, 14, 16], [8, 10, 13, 14], [6, 8, 10, 12]],
                                         "CatHeatEnable": 0})
    done = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(SHIPPED_IMAGE), "--file",
               str(tmp_path / "map.toml"), "--out", str(off))
    assert done.returncode == 0, done.stderr
    diff = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--diff", str(SHIPPED_IMAGE), str(off))
    assert diff.returncode == 1, diff.stderr
    assert diff.stdout.splitlines() == ["CatHeatEnable: A 1, B 0, B - A -1 -",
                                        "WarmUp.SparkByLoad[1][2] (x = 3000, y = 40): A 12, B 13, B - A 1 deg"]
    assert "image ecu.hex; B: image off.hex: 2 of 11 parameters differ" in diff.stderr
    same = daq("calibrate", "--a2l", str(SHIPPED_A2L), "--diff", str(off), str(tmp_path / "map.toml"))
    assert same.returncode == 0 and same.stdout == "", same.stderr
    assert "no difference in 2 parameters; 9 held by one side only" in same.stderr


def test_simulate_starts_from_an_image_and_refuses_another_version(tmp_path):
    off = tmp_path / "heating-off.hex"
    assert daq("calibrate", "--a2l", str(SHIPPED_A2L), "--image", str(SHIPPED_IMAGE), "--set", "CatHeatEnable=0",
               "--out", str(off)).returncode == 0
    done = daq("simulate", "--cycle", "hwfet", "--calibration", str(off), "--out", str(tmp_path / "run.mcap"),
               "--quiet")
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "run.truth.json").read_text())["calibration"] == {"cat_heat_enable": 0.0}
    other = tmp_path / "other.hex"
    image = bincopy.BinFile(str(SHIPPED_IMAGE))
    image.add_binary(b"coldphase ECU cal 0.9", 0x00410100, overwrite=True)  # the same layout, another version
    other.write_text(image.as_ihex())
    refused = daq("simulate", "--cycle", "hwfet", "--calibration", str(other), "--out", str(tmp_path / "x.mcap"))
    assert refused.returncode == 3 and refused.stderr.count("\n") == 1 and "an image of another version" \
        in refused.stderr, refused.stderr
