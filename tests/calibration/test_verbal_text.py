"""A parameter a file gives as text, as INCA and ASCET write a TAB_VERB one (``FESTWERT CatHeatEnable TEXT "off"``),
is the code its A2L's COMPU_VTAB gives that text: written by ``daq calibrate --file``, compared by ``--diff``.

Before: ``--file`` refused the whole file ("is given as text ('off'); give its number"), and ``--diff`` left such a
parameter out without a word."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.paths import REPO
from tests.helpers.processes import daq

IMAGE = REPO / "dbc" / "ecu.hex"
LINEAR = '''    /begin COMPU_METHOD CM_CatHeatEnable "CatHeatEnable: 1 - per bit, offset 0"
      LINEAR "%8.0" "-"
      COEFFS_LINEAR 1 0
    /end COMPU_METHOD
'''
VERBAL = '''    /begin COMPU_METHOD CM_CatHeatEnable "CatHeatEnable as ASCET declares a boolean"
      TAB_VERB "%d" ""
      COMPU_TAB_REF VT_CatHeatEnable
    /end COMPU_METHOD
    /begin COMPU_VTAB VT_CatHeatEnable "off and on" TAB_VERB 2
      0 "off"
      1 "on"
    /end COMPU_VTAB
'''


@pytest.fixture()
def verbal_a2l(tmp_path: Path) -> Path:
    text = (REPO / "dbc" / "ecu.a2l").read_text(encoding="latin-1")
    assert LINEAR in text
    path = tmp_path / "ecu_verbal.a2l"
    path.write_text(text.replace(LINEAR, VERBAL), encoding="latin-1")
    return path


def _dcm(tmp_path: Path, value: str) -> Path:
    path = tmp_path / "ascet.dcm"
    path.write_text(f'KONSERVIERUNG_FORMAT 2.0\n\nFESTWERT CatHeatEnable\n   TEXT "{value}"\nEND\n\n'
                    "FESTWERT CatHeatRetard\n   WERT 12.0\nEND\n", encoding="latin-1")
    return path


def test_a_text_value_is_written_as_its_code(tmp_path: Path, verbal_a2l: Path) -> None:
    before = daq("calibrate", "--a2l", str(verbal_a2l), "--image", str(IMAGE), "--get", "CatHeatEnable")
    assert before.returncode == 0 and before.stdout.split()[:3] == ["CatHeatEnable", "=", "1"], before.stderr
    out = tmp_path / "off.hex"
    done = daq("calibrate", "--a2l", str(verbal_a2l), "--image", str(IMAGE), "--file", str(_dcm(tmp_path, "off")),
               "--out", str(out))
    assert done.returncode == 0, done.stderr
    got = daq("calibrate", "--a2l", str(verbal_a2l), "--image", str(out), "--get", "CatHeatEnable,CatHeatRetard")
    assert got.returncode == 0, got.stderr
    assert [line.split()[:3] for line in got.stdout.splitlines()] == [["CatHeatEnable", "=", "0"],
                                                                      ["CatHeatRetard", "=", "12"]]


def test_diff_compares_a_text_value_as_its_code(tmp_path: Path, verbal_a2l: Path) -> None:
    diff = daq("calibrate", "--a2l", str(verbal_a2l), "--diff", str(IMAGE), str(_dcm(tmp_path, "off")))
    assert diff.returncode == 1, diff.stderr
    assert diff.stdout.splitlines()[0].startswith("CatHeatEnable: A 1, B 0")


def test_a_text_the_table_does_not_hold_is_one_line_and_nothing_is_written(tmp_path: Path, verbal_a2l: Path) -> None:
    out = tmp_path / "never.hex"
    done = daq("calibrate", "--a2l", str(verbal_a2l), "--image", str(IMAGE), "--file",
               str(_dcm(tmp_path, "maybe")), "--out", str(out))
    assert done.returncode == 3 and not out.exists()
    assert done.stderr.strip().splitlines() == [
        f"daq: error: {tmp_path / 'ascet.dcm'}: CatHeatEnable is given as text ('maybe'), which its COMPU_VTAB "
        "does not hold (it holds 'off', 'on'): nothing written"]


def test_a_text_for_a_parameter_without_a_table_is_one_line(tmp_path: Path) -> None:
    done = daq("calibrate", "--a2l", str(REPO / "dbc" / "ecu.a2l"), "--image", str(IMAGE), "--file",
               str(_dcm(tmp_path, "off")), "--out", str(tmp_path / "never.hex"))
    assert done.returncode == 3
    assert "CatHeatEnable is given as text ('off'), and its A2L conversion gives no texts" in done.stderr
