"""The A2Ls Vector's XCPlite demos (commit 917877c) wrote on CONNECT (tests/fixtures/xcplite_demos, MIT,
LICENSE.XCPlite beside them): ``daq a2l info/find`` on each, their arrays measured by name and their
parameters read offline from an image holding what each demo's source initialises them to.

No slave runs here (CI has no build of the demos): tests/xcp/test_xcplite_demos_live.py does that when
$COLDPHASE_XCPLITE_DEMOS names a folder of built demos (benchmarks/xcplite_demos.sh builds them).
"""

from __future__ import annotations

import struct
from pathlib import Path

import bincopy
import numpy as np
import pytest

from daq.a2l.database import load_a2l
from tests.helpers.paths import REPO
from tests.helpers.processes import daq

DEMOS = REPO / "tests" / "fixtures" / "xcplite_demos"
EVENTS = {"c_demo": ["mainloop"], "struct_demo": ["event", "event2"], "cpp_demo": ["SigGen1", "SigGen2", "mainloop"],
          "hello_xcp_cpp": ["calcAvg", "mainloop"], "multi_thread_demo": [f"task_{i}" for i in range(1, 9)]}
# c_demo's params_t as its main.c initialises it (counter_max, delay_us, test_byte1/2, map[8][8], curve[8])
C_MAP = [[0] * 8, [0, 1, 1, 1, 1, 1, 0, 0], *[[0, 1, 3, 3, 3, 1, 0, 0]] * 3, [0, 1, 1, 1, 1, 1, 0, 0], [0] * 8, [0] * 8]
C_CURVE = [0, 1, 2, 3, 4, 3, 2, 1]
# hello_xcp_cpp's uint8_t map[4][8], declared a MAP of x 4 by y 8 (its main.cpp)
CPP_MAP = [list(range(8)), list(range(11, 19)), list(range(21, 29)), list(range(31, 39))]


@pytest.mark.parametrize("demo", sorted(EVENTS))
def test_a2l_info_lists_every_event_of_each_demo(demo: str) -> None:
    done = daq("a2l", "info", str(DEMOS / f"{demo}.a2l"))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    listed = [line.split()[1] for line in done.stdout.split("XCP events:")[1].split("XCP transports:")[0].splitlines()
              if line.strip()]
    assert listed == EVENTS[demo]
    assert "none (give --xcp-host and --xcp-port)" in done.stdout  # XCPlite's A2Ls name no transport


def test_a2l_find_lists_maps_curves_and_struct_members() -> None:
    done = daq("a2l", "find", "params.*", "--a2l", str(DEMOS / "c_demo.a2l"))
    assert done.returncode == 0, done.stderr
    rows = {line.split()[0]: line for line in done.stdout.splitlines()[1:]}
    assert "MAP 8x8 [-128, 127]" in rows["params.map"] and "CURVE 8 [0, 1000]" in rows["params.curve"]
    assert "VALUE [0, 1000000]" in rows["params.delay_us"] and rows["params.delay_us"].split()[2] == "us"
    arrays = daq("a2l", "find", "*_f32", "--a2l", str(DEMOS / "c_demo.a2l"))  # measured on mainloop as well
    assert [line.split()[4:] for line in arrays.stdout.splitlines()[1:]] == [
        ["mainloop", "CHARACTERISTIC", "VAL_BLK", "8", "[-1000000000000,", "1000000000000]", "(daq", "calibrate,",
         "daq", "record)"],
        ["mainloop", "CHARACTERISTIC", "VAL_BLK", "8x4", "[-1000000000000,", "1000000000000]", "(daq", "calibrate,",
         "daq", "record)"]]
    members = daq("a2l", "find", "static_struct1_array*.struct_field.*", "--a2l", str(DEMOS / "struct_demo.a2l"))
    names = [line.split()[0] for line in members.stdout.splitlines()[1:]]
    members = ("word_field", "byte_field")  # memory order: struct2_t's int16_t comes first
    assert names == [f"static_struct1_array[{i}].struct_field.{m}" for i in range(8) for m in members]


def test_xcplite_arrays_are_measured_by_name_x_fastest() -> None:
    """c_demo's float array_f32[8] and matrix_f32[4][8] are CHARACTERISTICs (VAL_BLK, MATRIX_DIM 8 4) with a
    DAQ event: measured element by element, matrix_f32[j][i] at its C address (row j of 8 floats)."""
    a2l = load_a2l(DEMOS / "c_demo.a2l")
    row = a2l.resolve("matrix_f32[1]")
    assert [m.name for m in row][:2] == ["matrix_f32[1][0]", "matrix_f32[1][1]"]
    assert [m.address for m in row] == [0xFF50 + 32 + 4 * i for i in range(8)]
    elements = a2l.resolve("array_f32")
    assert len(elements) == 8 and {(m.extension, m.default_events, m.datatype) for m in elements} == {
        (2, (0,), "FLOAT32_IEEE")}
    assert a2l.fixed_events("matrix_f32[3][7]") == (0,)
    assert a2l.measurement("g_param64").extension == 3  # event-relative, XCPlite's A2lSetRelativeAddrMode


def _image(path: Path, epk: str, base: int, payload: bytes) -> Path:
    image = bincopy.BinFile()
    image.add_binary(epk.encode().ljust(32, b"\0"), 0x80000000)  # the EPK segment, as XCPlite declares it
    image.add_binary(payload, base)
    path.write_text(image.as_ihex())
    return path


def test_parameters_read_offline_as_the_demos_source_sets_them(tmp_path: Path) -> None:
    params = struct.pack("<HxxIbb64bxx8f", 1024, 1000, 1, -1, *np.ravel(C_MAP).tolist(), *C_CURVE)
    image = _image(tmp_path / "c_demo.hex", "V1.5", 0x80010000, params)
    got = daq("calibrate", "--a2l", str(DEMOS / "c_demo.a2l"), "--image", str(image),
              "--get", "params.counter_max,params.delay_us,params.test_byte2,params.map,params.curve")
    assert got.returncode == 0, got.stderr
    assert got.stdout.splitlines() == ["params.counter_max = 1024", "params.delay_us = 1000 us",
                                       "params.test_byte2 = -1", f"params.map = {C_MAP}",
                                       f"params.curve = {C_CURVE} Volt"]
    a2l = load_a2l(DEMOS / "hello_xcp_cpp.a2l")
    cpp = _image(tmp_path / "cpp.hex", "108", 0x80010000 + 0x18, bytes(np.ravel(CPP_MAP).astype(np.uint8)))
    map_ = daq("calibrate", "--a2l", str(a2l.path), "--image", str(cpp), "--get", "params.map")
    assert map_.returncode == 0, map_.stderr
    # a row per y point (8) of the x points (4): value(x, y) = map[x][y] of the C array
    assert map_.stdout.strip() == f"params.map = {np.array(CPP_MAP).T.tolist()}"


def test_a_typedef_defined_twice_is_read_and_said_once(tmp_path: Path) -> None:
    """cpp_demo's A2L defines TYPEDEF_CHARACTERISTIC C_delay_us twice (0 .. 999999 and 0 .. 100000 us)."""
    image = _image(tmp_path / "cpp.hex", "V1_23_50_25", 0x8002004C, struct.pack("<I", 1000))
    bincopy_image = bincopy.BinFile(str(image))
    bincopy_image.add_binary(struct.pack("<I", 2000), 0x8003004C)
    image.write_text(bincopy_image.as_ihex())
    got = daq("calibrate", "--a2l", str(DEMOS / "cpp_demo.a2l"), "--image", str(image),
              "--get", "SigGen1.delay_us,SigGen2.delay_us")
    assert got.returncode == 0, got.stderr
    assert got.stdout.splitlines() == ["SigGen1.delay_us = 1000 us", "SigGen2.delay_us = 2000 us"]
    assert got.stderr.count("defines TYPEDEF_CHARACTERISTIC C_delay_us more than once") == 1, got.stderr


def test_struct_demo_whole_structures_planned_once_each() -> None:
    """Every scalar of struct_demo's structures on their events, a name asked twice (or inside a whole
    structure asked as well) planned once, in the order asked."""
    from daq.experiment import MeasureRequest
    from daq.sources.xcp.plan import plan_lists

    a2l = load_a2l(DEMOS / "struct_demo.a2l")
    names = ["counter", "static_struct1_array", "static_struct1_array[3].word_field", "heap_struct1",
             "local_struct1_array", "static_struct1", "local_struct1", "counter"]
    event, event2 = plan_lists(a2l, [MeasureRequest(name) for name in names])
    assert (event.event.name, event2.event.name) == ("event", "event2")
    measured = [m.name for m in event.measurements]
    assert len(measured) == len(set(measured)) == 1 + len(a2l.resolve("static_struct1_array")) + len(
        a2l.resolve("local_struct1_array")) + len(a2l.resolve("static_struct1")) + len(a2l.resolve("local_struct1"))
    assert measured[:2] == ["counter", "static_struct1_array[0].byte_field"]
    assert [m.name for m in event2.measurements] == [m.name for m in a2l.resolve("heap_struct1")]
