"""Real A2L files from public repositories (tests/xcp/a2l_real, sources and licenses in its README) that
showed a bug in daq/a2l/: each read as ASAM MCD-2 MC reads it, checked against pya2ldb where it is
the reference, and every refusal one line with its exit code, never a traceback or a hang."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coldphase.errors import BadInputError
from daq.a2l.cal_names import parameter_names, resolve_parameter
from daq.a2l.database import load_a2l

REAL = Path(__file__).with_name("a2l_real")
ROOT = Path(__file__).resolve().parents[2]
DEMO = "asap2_demo_v161_cut.a2l"
TAB = "ASAM.M.SCALAR.UBYTE.TAB_"
RAW = np.array([0, 1, 2, 3, 13, 14, 100])


def daq(*args: str, cache: Path) -> subprocess.CompletedProcess:
    env = {"COLDPHASE_CACHE_DIR": str(cache), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "daq.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=120)


@pytest.fixture(scope="module")
def demo():
    return load_a2l(REAL / DEMO)


@pytest.mark.parametrize(("name", "kind", "physical"), [
    # the COMPU_TAB's DEFAULT_VALUE_NUMERIC 300.56 outside -3 .. 13, interpolated inside
    ("INTP_DEFAULT_VALUE", "TAB_INTP", [100, 101, 102, 103, 111, 300.56, 300.56]),
    ("INTP_NO_DEFAULT_VALUE", "TAB_INTP", [100, 101, 102, 103, 111, 111, 111]),  # border values held
    # the COMPU_METHOD says TAB_INTP, its COMPU_TAB TAB_NOINTP: the table's own kind decides
    ("NOINTP_DEFAULT_VALUE", "TAB_NOINTP", [100, 300.56, 102, 300.56, 111, 300.56, 300.56]),
    ("NOINTP_NO_DEFAULT_VALUE", "TAB_NOINTP", [100, np.nan, 102, np.nan, 111, np.nan, np.nan]),
])
def test_the_asam_demo_tables_default_value_and_kind(demo, name: str, kind: str, physical: list[float]) -> None:
    measurement = demo.measurement(TAB + name)
    assert measurement.conversion.kind == kind
    np.testing.assert_allclose(measurement.to_physical(RAW), physical)


def test_the_asam_demo_tables_agree_with_pya2l(demo) -> None:
    from pya2l.api import inspect

    session = demo.session
    for name in ("INTP_DEFAULT_VALUE", "NOINTP_DEFAULT_VALUE"):
        reference = inspect.Measurement(session, TAB + name).compuMethod
        ours = demo.measurement(TAB + name).to_physical(RAW)
        np.testing.assert_allclose(ours, [float(reference.int_to_physical(int(raw))) for raw in RAW])


def test_a_bit_masked_parameter_is_refused_not_read_whole(demo) -> None:
    assert resolve_parameter(demo, "ASAM.C.SCALAR.UWORD.IDENTICAL").address == 0x810002  # BIT_MASK 0xFFFF: all
    with pytest.raises(BadInputError, match="BITMASK_0010 .* has a BIT_MASK 0x10: a parameter of some bits"):
        resolve_parameter(demo, "ASAM.C.SCALAR.UWORD.IDENTICAL.BITMASK_0010")


def test_pointer_members_are_left_out_and_named(tmp_path: Path) -> None:
    a2l = load_a2l(REAL / "a2ltool_update_typedef_test1.a2l")
    members = [(m.name, m.address) for m in a2l.resolve("struct_b")]
    assert not any(".pPrev" in name or ".pNext" in name for name, _ in members)  # StructB's pointers at itself
    assert members[0] == ("struct_b.s1.enumval", 0x9048)
    assert [(m.name, m.address) for m in a2l.resolve("TEST_structarr_arr")][10:12] == [
        ("TEST_structarr_arr[1][0].value", 0x90CC), ("TEST_structarr_arr[1][1].value", 0x90D0)]
    for name, message in (("struct_b.pNext", "struct_b.pNext .* has an ADDRESS_TYPE"),
                          ("TEST_structptr", "TEST_structptr .* has an ADDRESS_TYPE"),
                          ("TEST_structptr_arr", "typedef LongPointer_TestStruct .* pointer type")):
        with pytest.raises(BadInputError, match=message):
            a2l.resolve(name)
    assert parameter_names(a2l) == []  # no CHARACTERISTIC, and the pointers' structures are not walked
    found = daq("a2l", "find", "*", "--a2l", str(REAL / "a2ltool_update_typedef_test1.a2l"), cache=tmp_path)
    assert found.returncode == 0, found.stderr
    assert "Traceback" not in found.stderr
    assert re.search(r"^TEST_structptr +- +- +- +- +not recordable: has an ADDRESS_TYPE \(a pointer\): only direct "
                     "addresses are measured$", found.stdout, re.M)


def test_an_unclosed_a2ml_is_one_line_not_a_hang(tmp_path: Path) -> None:
    info = daq("a2l", "info", str(REAL / "asap2_testfile.a2l"), cache=tmp_path)
    assert info.returncode == 3
    assert info.stderr.strip().splitlines() == [
        f"daq: error: {REAL / 'asap2_testfile.a2l'}:17: damaged A2L: the A2ML's '{{' here has no '}}' before "
        "/end A2ML on line 41 (1 left open)"]


def _cut(folder: Path, *patterns: str, extra: str = "") -> Path:
    """The blocks of asap2_testfile.a2l (too damaged to read whole) that ``patterns`` match, in a PROJECT."""
    text = (REAL / "asap2_testfile.a2l").read_text(encoding="utf-8-sig")
    blocks = [re.search(pattern, text, re.S) for pattern in patterns]
    assert all(blocks)
    folder.mkdir(exist_ok=True)
    cut = folder / "cut.a2l"
    body = "\n".join(block.group(0) for block in blocks if block)
    cut.write_text(f'ASAP2_VERSION 1 60\n/begin PROJECT P ""\n/begin MODULE M ""\n{body}\n{extra}/end MODULE\n'
                   "/end PROJECT\n")
    return cut


def test_a_bit_operation_is_refused(tmp_path: Path) -> None:
    cut = _cut(tmp_path, r"/begin MEASUREMENT\s+Measurement_1\b.*?/end MEASUREMENT")
    assert "RIGHT_SHIFT 4" in cut.read_text()
    with pytest.raises(BadInputError, match="Measurement_1 in cut.a2l has a BIT_OPERATION"):
        load_a2l(cut).resolve("Measurement_1")


def test_a_variable_in_another_byte_order_than_the_ecu_is_refused(tmp_path: Path) -> None:
    mod_common = r"/begin MOD_COMMON.*?/end MOD_COMMON"  # BYTE_ORDER MSB_FIRST
    array = r"/begin MEASUREMENT\s+/\* Name +\*/\s+Measurement_3_Array\b.*?/end MEASUREMENT"
    same = load_a2l(_cut(tmp_path, mod_common, array)).resolve("Measurement_3_Array")
    assert [m.address for m in same[:2]] == [0x4000074C, 0x4000074E] and len(same) == 8  # ARRAY_SIZE 8
    swapped = '/begin MEASUREMENT swapped "" UWORD NO_COMPU_METHOD 0 0 0 65535\nECU_ADDRESS 0x100 BYTE_ORDER MSB_LAST\n'
    other = _cut(tmp_path / "other", mod_common, extra=swapped + "/end MEASUREMENT\n")
    with pytest.raises(BadInputError, match="swapped in cut.a2l has BYTE_ORDER MSB_LAST, the ECU .MOD_COMMON. "
                                            "MSB_FIRST"):
        load_a2l(other).resolve("swapped")


def test_an_unquoted_include_is_named_as_pya2ldb_reads_it(tmp_path: Path) -> None:
    (tmp_path / "module.a2l").write_text('/begin MODULE M ""\n/end MODULE\n')
    (tmp_path / "project.a2l").write_text('/begin PROJECT P ""\n  /include module.a2l\n/end PROJECT\n')
    info = daq("a2l", "info", str(tmp_path / "project.a2l"), cache=tmp_path / "cache")
    assert info.returncode == 3
    assert info.stderr.strip().splitlines() == [
        f"daq: error: {tmp_path / 'project.a2l'}:2: pya2ldb reads the unquoted /include module.a2l as "
        "'odule.a2': write it /include \"module.a2l\""]


def test_a_syntax_error_before_pya2ldb_gives_up_is_the_line_named(tmp_path: Path) -> None:
    """pyxcp's own EtasCANMonitoring.a2l (shipped in its package, LGPL: read there, not copied): PROJECT_NO
    takes an ident, not the string "1.0"; pya2ldb logs that, then raises a TypeError on the FRAME."""
    import pyxcp

    a2l = Path(pyxcp.__file__).parent / "aml" / "EtasCANMonitoring.a2l"
    if not a2l.exists():
        pytest.skip(f"pyxcp {pyxcp.__version__} ships no aml/EtasCANMonitoring.a2l")
    info = daq("a2l", "info", str(a2l), cache=tmp_path)
    assert info.returncode == 3
    assert info.stderr.strip().splitlines() == [
        f"daq: error: {a2l}:9: damaged A2L: Invalid param: ProjectNumber token: '1.0' (column 16)"]


def test_an_address_beyond_32_bits_is_refused(tmp_path: Path) -> None:
    """pya2ldb refuses an ECU_ADDRESS over 32 bits itself; an array's element can still end beyond them, and
    XCP's ODT entries hold 32 address bits."""
    path = tmp_path / "wide.a2l"
    measurement = '/begin MEASUREMENT {} "" ULONG NO_COMPU_METHOD 0 0 0 1 ECU_ADDRESS 0xFFFFFFF8 {} /end MEASUREMENT\n'
    path.write_text('ASAP2_VERSION 1 71\n/begin PROJECT P ""\n/begin MODULE M ""\n'
                    + measurement.format("fits", "MATRIX_DIM 2") + measurement.format("wide", "MATRIX_DIM 3")
                    + "/end MODULE\n/end PROJECT\n")
    a2l = load_a2l(path)
    assert [m.address for m in a2l.resolve("fits")] == [0xFFFFFFF8, 0xFFFFFFFC]
    with pytest.raises(BadInputError, match=r"wide\[2\] in wide.a2l: address 0x100000000 does not fit XCP's 32 bits"):
        a2l.resolve("wide")
