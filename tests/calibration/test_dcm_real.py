"""DCM files in the layouts other tools write them, read by ``daq.calibration.dcm`` with the numbers they hold.

Each text below is a minimal file written for this test in one real tool's layout, as found in public files
(none copied; ``benchmarks/bench_dcm.py`` runs the reader on the collected originals):

- ETAS CDM V7.2.17 (INCA's data manager; huibing/dcm_utils' NT3_ALPS files): ``* encoding="gb2312"`` first,
  names and LANGNAMEs with trailing blanks (``~`` below), 16-digit decimals, ST/X and WERT six to a line with
  blanks at the end, ``*SSTX<TAB>axis`` in GRUPPENKENNLINIE/-KENNFELD, the STUETZSTELLENVERTEILUNG after them;
- ASCET 6.1 (kjw8118/DCM's test files): a header of ``Damos*`` options whose paths hold a backslash and
  a form feed, booleans and enumerations as TEXT, ``*SSTX<TAB>distrib\\Module_Block_Diagram``;
- Matlab's mat2dcm (muellerj/mat2dcm's specs): CRLF, windows-1250, values ``%1.3f``, TEXT rows and
  ST_TX/X text axes;
- the ANTLR DCM grammar's test file (Luncher91/DCMParser): a UTF-8 byte order mark, MODULKOPF lines
  without END, VARIANTENKODIERUNG, comments inside blocks, ``WERT true``.

And end to end: ``daq calibrate --image dbc/ecu.hex --file`` and ``--diff`` with a file in CDM's layout,
and a real tool's file of another ECU's names refused in one line (exit 3).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coldphase.errors import BadInputError
from daq.calibration import dcm
from daq.calibration.files import read_file, write_file
from tests.helpers.paths import REPO
from tests.helpers.processes import daq

A2L, IMAGE = REPO / "dbc" / "ecu.a2l", REPO / "dbc" / "ecu.hex"

CDM = """* encoding="gb2312"
* DAMOS\xb8\xf1\xca\xbd
* Created by CDM V7.2.17 Build 86
* Creation date: 2025/2/20 17:36:49
*
* \xcf\xee\xc4\xbf: cal_merge\\demo

KONSERVIERUNG_FORMAT 2.0

* Version: 0
* Memory segments:
*  segment_0_type_data DATA INTERN 0xA0380000 0x40000


FESTWERT Dmpr_CtrlEna_C~
   LANGNAME "\xd7\xe8\xc4\xe1\xc6\xf7 enable"~
   EINHEIT_W "unitless"
   WERT 1.0000000000000000
END

GRUPPENKENNLINIE Dmpr_ICmd_T 9
   LANGNAME "damping ratio to current"~
   EINHEIT_X "percent"
   EINHEIT_W "mA"
*SSTX\tDmpr_Rat_Ax
   ST/X   0.0000000000000000   12.5000000000000000   25.0000000000000000   37.5000000000000000   \
50.0000000000000000   62.5000000000000000~
   ST/X   75.0000000000000000   87.5000000000000000   100.0000000000000000~
   WERT   320.0000000000000000   480.0000000000000000   640.0000000000000000   800.0000000000000000   \
960.0000000000000000   1120.0000000000000000~
   WERT   1280.0000000000000000   1440.0000000000000000   1600.0000000000000000~
END

GRUPPENKENNFELD Dmpr_Gain_M 2 2
   LANGNAME ""~
   EINHEIT_X "percent"
   EINHEIT_Y "km/h"
   EINHEIT_W "-"
*SSTX\tDmpr_Rat2_Ax
*SSTY\tVeh_Spd_Ax
   ST/X   0.0000000000000000   100.0000000000000000~
   ST/Y   -20.5000000000000000
   WERT   1.0000000000000000   1.2500000000000000~
   ST/Y   120.0000000000000000
   WERT   0.7500000000000000   1.0E+03~
END

STUETZSTELLENVERTEILUNG Dmpr_Rat_Ax 9
   LANGNAME "damping ratio axis"~
   EINHEIT_X "percent"
   ST/X   0.0000000000000000   12.5000000000000000   25.0000000000000000   37.5000000000000000   \
50.0000000000000000   62.5000000000000000~
   ST/X   75.0000000000000000   87.5000000000000000   100.0000000000000000~
END

STUETZSTELLENVERTEILUNG Dmpr_Rat2_Ax 2
   ST/X   0.0000000000000000   100.0000000000000000~
END

STUETZSTELLENVERTEILUNG Veh_Spd_Ax 2
   ST/X   -20.5000000000000000   120.0000000000000000~
END
""".replace("\\\n", "").replace("~", "   ")

ASCET = """* DAMOS format
* Created by ASCET
* Creation date: 21.11.2012 17:06:25
*
* DamosDataFilePath: 'c:\\ETASData\\ASCET6.1\\demo.dcm'
* DamosBooleanFormat: 'String'
* DamosInputLogFile: 'c:ETASLogFilesASCET\x0cilein.log'

KONSERVIERUNG_FORMAT 2.0

FESTWERTEBLOCK temps 4
   LANGNAME "sample temperatures"~
   EINHEIT_W "\xb0C"
   WERT   0.75   -0.25   0.5   1.5~
END

FESTWERT log~
   LANGNAME ""~
   EINHEIT_W ""
   TEXT "false"
END

FESTWERTEBLOCK matrix 3 @ 2
   LANGNAME ""~
   EINHEIT_W ""
   WERT   0.0   0.25   0.5~
   WERT   1.0   1.25   1.5~
END

GRUPPENKENNLINIE group 3
   LANGNAME ""~
   EINHEIT_X ""
   EINHEIT_W ""
*SSTX\tdistrib\\Module_Block_Diagram
   WERT   -10.0   1.0   5.937~
END

STUETZSTELLENVERTEILUNG distrib 3
   LANGNAME "object length"~
   EINHEIT_X "m"
   ST/X   1.0   2.0   3.0~
END

FESTWERT sdisc~
   LANGNAME ""~
   EINHEIT_W ""
   WERT -98
END
""".replace("~", "   ")

MAT2DCM = """* DCM export
* User: someone
* Date: 03-Jul-2015
* Script Version: 0.0.1


KONSERVIERUNG_FORMAT 2.0

FESTWERT K_SCALAR
   WERT 1.500
END

FESTWERTEBLOCK K_MATRIX 3 @ 2
   WERT   1.500   0.000   10.500
   WERT   0.000   1.000   2.000
END

KENNLINIE KL_TEXT_AXIS 3
   ST_TX/X   "f\xfch"   "ba\xdf"   "baz"
   WERT   1.000   -10.200   5.000
END

KENNLINIE KL_TEXT_VALUES 3
   ST/X   1.000   2.000   3.000
   TEXT   "foo"   "bar"   "baz"
END

KENNFELD KF_TABLE 3 2
   ST/X   -10.000   0.000   100.000
   ST/Y   0.000
   WERT   0.000   0.000   0.000
   ST/Y   1.000
   WERT   -1.000   0.000   10.000
END
"""

GRAMMAR = """\ufeff!comment 1
 *comment 2
.comment 3

KONSERVIERUNG_FORMAT 2.0

VARIANTENKODIERUNG
\tKRITERIUM gear 1 2.0 .3 4E5 -7 true false
END

MODULKOPF head "line 1"
MODULKOPF "line 2"

FESTWERT accel
\tLANGNAME "acceleration"
\t* comment
\tDISPLAYNAME asam_accel
\tVAR var1=1.0
\tFUNKTION first
\tEINHEIT_W "m/s\xb2"
\t* comment
\tWERT 7.123
* comment
END

FESTWERT flag
\tEINHEIT_W "boolean"
\tWERT true
END

TEXTSTRING greeting
\tTEXT "hello"
END
"""


def _write(tmp_path: Path, name: str, text: str, encoding: str, newline: str = "\n") -> Path:
    path = tmp_path / name
    path.write_bytes(text.replace("\n", newline).encode(encoding))
    return path


def _by_name(path: Path) -> tuple[dict, list[str]]:
    data = dcm.read_with_notes(path)
    return {p.name: p for p in data.parameters}, data.notes


def test_cdm_layout_gb2312_shared_axes(tmp_path):
    raw = CDM.encode("latin-1")  # the escapes above are gb2312 bytes: write them as they are
    path = tmp_path / "cdm.DCM"
    path.write_bytes(raw)
    params, notes = _by_name(path)
    assert list(params) == ["Dmpr_CtrlEna_C", "Dmpr_ICmd_T", "Dmpr_Gain_M"]
    assert params["Dmpr_CtrlEna_C"].description == "阻尼器 enable" and float(params["Dmpr_CtrlEna_C"].values) == 1
    curve = params["Dmpr_ICmd_T"]
    assert curve.kind == "curve" and curve.x.tolist() == [0, 12.5, 25, 37.5, 50, 62.5, 75, 87.5, 100]
    assert curve.values.tolist() == [320, 480, 640, 800, 960, 1120, 1280, 1440, 1600] and curve.unit == "mA"
    gain = params["Dmpr_Gain_M"]
    assert gain.x.tolist() == [0, 100] and gain.y.tolist() == [-20.5, 120]
    assert gain.values.tolist() == [[1.0, 1.25], [0.75, 1000.0]] and gain.unit_y == "km/h"
    assert notes == [f"{path}: 3 STUETZSTELLENVERTEILUNG (Dmpr_Rat_Ax, Dmpr_Rat2_Ax, Veh_Spd_Ax) read as the "
                     f"axes of the curves and maps that name them; a shared axis (an A2L AXIS_PTS) is not a "
                     f"parameter this project writes"]


def test_ascet_layout_group_curve_takes_its_shared_axis(tmp_path):
    params, notes = _by_name(_write(tmp_path, "ascet.dcm", ASCET, "latin-1"))
    assert list(params) == ["temps", "log", "matrix", "group", "sdisc"]
    assert params["temps"].values.tolist() == [0.75, -0.25, 0.5, 1.5] and params["temps"].unit == "°C"
    assert params["log"].text == "false"
    assert params["matrix"].values.tolist() == [[0.0, 0.25, 0.5], [1.0, 1.25, 1.5]]
    group = params["group"]  # no ST/X of its own: the points of STUETZSTELLENVERTEILUNG distrib
    assert group.x.tolist() == [1.0, 2.0, 3.0] and group.values.tolist() == [-10.0, 1.0, 5.937]
    assert int(params["sdisc"].values) == -98 and params["sdisc"].values.dtype.kind == "i"
    assert len(notes) == 1 and "1 STUETZSTELLENVERTEILUNG (distrib) read as the axes" in notes[0]


def test_mat2dcm_layout_crlf_text_blocks_named(tmp_path):
    path = _write(tmp_path, "labels.dcm", MAT2DCM, "cp1250", "\r\n")
    params, notes = _by_name(path)
    assert list(params) == ["K_SCALAR", "K_MATRIX", "KF_TABLE"]
    assert float(params["K_SCALAR"].values) == 1.5
    assert params["K_MATRIX"].values.tolist() == [[1.5, 0.0, 10.5], [0.0, 1.0, 2.0]]
    assert params["KF_TABLE"].values.tolist() == [[0, 0, 0], [-1, 0, 10]] and params["KF_TABLE"].y.tolist() == [0, 1]
    assert notes == [
        f"{path} line 18: KENNLINIE KL_TEXT_AXIS skipped: its x axis is text ('füh' 'baß' 'baz'), and a "
        f"parameter of this project holds numbers",
        f"{path} line 23: KENNLINIE KL_TEXT_VALUES skipped: its values are text ('foo' 'bar' 'baz'), and a "
        f"parameter of this project holds numbers"]


def test_grammar_test_layout_bom_modulkopf_booleans(tmp_path):
    params, notes = _by_name(_write(tmp_path, "free.dcm", GRAMMAR, "utf-8"))
    assert list(params) == ["accel", "flag"]  # MODULKOPF has no END: the blocks after it are read
    assert float(params["accel"].values) == 7.123 and params["accel"].unit == "m/s²"
    assert params["accel"].description == "acceleration"
    assert int(params["flag"].values) == 1
    assert len(notes) == 1 and "line 31: TEXTSTRING greeting skipped: a TEXTSTRING is a string" in notes[0]


@pytest.mark.parametrize("text, message", [
    ("FESTWERT A\n   WERT 12.34\n\nKENNLINIE B 2\n   ST/X 0 1\n   WERT 1 2\nEND\n",
     "line 1: FESTWERT A has no END before KENNLINIE at line 4"),
    ("GRUPPENKENNLINIE C 2\n*SSTX\tAX\n   ST/X 0 2\n   WERT 1 2\nEND\nSTUETZSTELLENVERTEILUNG AX 2\n   ST/X 0 1\nEND\n",
     "line 1: GRUPPENKENNLINIE C: its ST/X [0, 2] is not STUETZSTELLENVERTEILUNG AX's (line 6) [0, 1]"),
    ("GRUPPENKENNLINIE C 2\n*SSTX\tAX\n   WERT 1 2\nEND\n",
     "line 1: GRUPPENKENNLINIE C: no ST/X, and its axis AX (*SSTX) is not in the file"),
    ("FESTWERT H\n   WERT 0x1F\nEND\n", "line 2: expected numbers, not '0x1F'"),
    ("FESTWERTEBLOCK I 2\n   WERT 1e999 NaN\nEND\n", "line 2: expected numbers, not '1e999 NaN'"),
    ("KENNFELD M 2 2\n   ST/X 0 1\n   ST/Y 0\n   WERT 1\n   ST/Y 1\n   WERT 2 3 4\nEND\n",
     "line 1: KENNFELD M: rows of [1, 3] values after each ST/Y where its size says 2"),
    ("FUNKTIONEN\n   FKT F \"1\" \"\"\nFESTWERT A\n   WERT 1\nEND\n",
     "line 1: FUNKTIONEN has no END before FESTWERT at line 3"),
    ("VARIANTENKODIERUNG\n   KRITERIUM gear 1 2\n", "line 1: VARIANTENKODIERUNG has no END"),
])
def test_malformed_is_one_line_with_its_line(text, message):
    with pytest.raises(BadInputError) as error:
        dcm.loads(text, "bad.dcm")
    assert str(error.value) == f"bad.dcm {message}"


def test_a_distribution_given_as_st_y_as_marc_exports_it():
    """MARC's DCM exports write a STUETZSTELLENVERTEILUNG's points as ST/Y (a Matlab script of
    the SPS toolbox corrects them to ST/X before other tools read them)."""
    (curve,) = dcm.loads("STUETZSTELLENVERTEILUNG AX 3\n   ST/Y 0 5 10\nEND\n"
                         "GRUPPENKENNLINIE C 3\n*SSTX AX\n   WERT 1 2 4\nEND\n", "marc.dcm")
    assert curve.x.tolist() == [0, 5, 10] and curve.values.tolist() == [1, 2, 4]


def test_a_name_given_twice_is_read_once_the_first_named():
    data = dcm.load("FESTWERT A\n   WERT 1\nEND\nFESTWERT B\n   WERT 2\nEND\nFESTWERT A\n   WERT 3\nEND\n", "two.dcm")
    assert [(p.name, int(p.values)) for p in data.parameters] == [("B", 2), ("A", 3)]
    assert data.notes == ["two.dcm line 1: FESTWERT A skipped: the file gives A again at line 7, which is read"]


def test_comments_at_line_ends_and_numbers_of_the_grammar():
    text = ("FESTWERTEBLOCK B 7   * seven values\n   WERT 1.0E+03 -.5 +3 .25 4E5 nan -inf ! the rest\nEND\n"
            "FESTWERT N\n   LANGNAME \"a \\\"quoted\\\" word\" // said so\n   WERT 18446744073709551615\nEND\n")
    b, n = dcm.loads(text, "c.dcm")
    assert b.values[:5].tolist() == [1000.0, -0.5, 3, 0.25, 400000.0]
    assert np.isnan(b.values[5]) and b.values[6] == -np.inf  # as --save writes a float32 an image holds
    assert n.description == 'a "quoted" word' and int(n.values) == 18446744073709551615


def test_write_then_read_keeps_what_latin1_cannot_hold(tmp_path):
    path = tmp_path / "cdm.DCM"
    path.write_bytes(CDM.encode("latin-1"))
    original = read_file(path)
    copy = tmp_path / "copy.dcm"
    write_file(copy, original)
    assert copy.read_bytes().startswith(b'* encoding="UTF-8"\n')
    back = read_file(copy)
    assert [p.name for p in back] == [p.name for p in original]
    for a, b in zip(original, back):
        assert (a.description, a.unit, a.unit_x, a.unit_y) == (b.description, b.unit, b.unit_x, b.unit_y)
        np.testing.assert_array_equal(a.values, b.values)
        for axis in ("x", "y"):
            if getattr(a, axis) is not None:
                np.testing.assert_array_equal(getattr(a, axis), getattr(b, axis))


INCA_FOR_ECU = """* encoding="UTF-8"
* DAMOS format
* Created by CDM V7.2.17 Build 86
* Creation date: 2025/2/20 19:34:19

KONSERVIERUNG_FORMAT 2.0

FUNKTIONEN
   FKT CatHeat "1.0" "Katalysatorheizung"
END

FESTWERT CatHeatRetard~
   LANGNAME "Zündwinkelrücknahme"~
   FUNKTION CatHeat
   EINHEIT_W "deg"
   WERT 12.0000000000000000
END

FESTKENNLINIE WarmUp.IdleByCoolant 6
   LANGNAME "idle raise"~
   EINHEIT_X ""
   EINHEIT_W "rpm"
   ST/X   -30.0000000000000000   -10.0000000000000000   10.0000000000000000   30.0000000000000000   \
50.0000000000000000   70.0000000000000000~
   WERT   500.0000000000000000   300.0000000000000000   200.0000000000000000   100.0000000000000000   \
0.0000000000000000~
   WERT   0.0000000000000000~
END
""".replace("\\\n", "").replace("~", "   ")


def test_calibrate_an_image_from_a_cdm_file(tmp_path):
    foreign = _write(tmp_path, "inca.DCM", INCA_FOR_ECU, "utf-8", "\r\n")
    out = tmp_path / "new.hex"
    done = daq("calibrate", "--a2l", str(A2L), "--image", str(IMAGE), "--file", str(foreign), "--out", str(out))
    assert done.returncode == 0, done.stderr
    got = daq("calibrate", "--a2l", str(A2L), "--image", str(out), "--get", "CatHeatRetard,WarmUp.IdleByCoolant")
    assert got.returncode == 0, got.stderr
    assert got.stdout.splitlines() == ["CatHeatRetard = 12 deg",
                                       "WarmUp.IdleByCoolant = [500, 300, 200, 100, 0, 0] rpm"]
    diff = daq("calibrate", "--a2l", str(A2L), "--diff", str(IMAGE), str(foreign))
    assert diff.returncode == 1, diff.stderr
    assert diff.stdout.splitlines() == ["CatHeatRetard: A 23, B 12, B - A -11 deg",
                                        "WarmUp.IdleByCoolant[0] (x = -30): A 400, B 500, B - A 100 rpm"]


def test_diff_of_two_foreign_layouts(tmp_path):
    """The same data in CDM's layout (UTF-8, CRLF, 16 digits) and mat2dcm's (cp1250, %1.3f): no difference;
    one cell changed in the second: that cell."""
    cdm = _write(tmp_path, "inca.DCM", INCA_FOR_ECU, "utf-8", "\r\n")
    mat = ("* DCM export\n\nKONSERVIERUNG_FORMAT 2.0\n\nFESTWERT CatHeatRetard\n   WERT 12.000\nEND\n\n"
           "KENNLINIE WarmUp.IdleByCoolant 6\n   ST/X   -30.000   -10.000   10.000   30.000   50.000   70.000\n"
           "   WERT   500.000   300.000   200.000   100.000   0.000   {last}\nEND\n")
    same = _write(tmp_path, "same.dcm", mat.format(last="0.000"), "cp1250", "\r\n")
    done = daq("calibrate", "--a2l", str(A2L), "--diff", str(cdm), str(same))
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().endswith("no difference in 2 parameters")
    other = _write(tmp_path, "other.dcm", mat.format(last="50.000"), "cp1250", "\r\n")
    done = daq("calibrate", "--a2l", str(A2L), "--diff", str(cdm), str(other))
    assert done.returncode == 1, done.stderr
    assert done.stdout.splitlines() == ["WarmUp.IdleByCoolant[5] (x = 70): A 0, B 50, B - A 50 rpm"]


def test_a_real_tools_file_of_another_ecu_is_one_line(tmp_path):
    path = tmp_path / "other.DCM"
    path.write_bytes(CDM.encode("latin-1").replace(b"\n", b"\r\n"))
    done = daq("calibrate", "--a2l", str(A2L), "--image", str(IMAGE), "--file", str(path),
               "--out", str(tmp_path / "x.hex"))
    assert done.returncode == 3
    lines = done.stderr.strip().splitlines()
    assert lines[-1].startswith("daq: error: Dmpr_CtrlEna_C is not a CHARACTERISTIC (or an INSTANCE member) of "
                                "ecu.a2l") and "Traceback" not in done.stderr
    assert lines[:-1] == [f"note: {path}: 3 STUETZSTELLENVERTEILUNG (Dmpr_Rat_Ax, Dmpr_Rat2_Ax, Veh_Spd_Ax) read as "
                          f"the axes of the curves and maps that name them; a shared axis (an A2L AXIS_PTS) is not "
                          f"a parameter this project writes"]
    assert not (tmp_path / "x.hex").exists()
