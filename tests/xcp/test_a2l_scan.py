"""A first start of a large A2L reads its recorded variables from a cut-out of the file
(daq/a2l/scan.py), parsed by pya2ldb; the full parse runs in a background process, which checks
the cut-out's reading against its own. Here the corpus files are treated as large
(``COLDPHASE_A2L_SCAN_BYTES=0``): every variable reads as from the full parse, errors included."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import pytest

from coldphase.errors import BadInputError
from daq.a2l.database import load_a2l
from daq.a2l.background import lock_path
from daq.a2l.cache import CHECK_NAME, open_a2l
from daq.a2l.scan import ScanError, cut_a2l, module_blocks

CORPUS = Path(__file__).with_name("a2l_corpus")
WANTED = {
    "structures.a2l": ["params", "params.trim[2]", "params.flags", "axes[1].pos.y", "loop_delay", "params.nope"],
    "arrays.a2l": ["Curve", "Map[1]", "MapCol[1][2]", "Gear", "Odometer", "Offset", "Legacy", "Huge"],
    "conversions.a2l": ["Coolant", "Manifold", "Rail", "Torque", "State", "Level", "Supply", "Scaled", "Dangling"],
}


def _read(a2l, name: str) -> str:
    try:
        return repr(a2l.resolve(name))  # a NaN default is not equal to itself
    except BadInputError as error:
        return str(error)


def _wait_for_background(entry: Path, timeout_s: float = 180) -> None:
    deadline = time.monotonic() + timeout_s
    while lock_path(entry).exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not lock_path(entry).exists(), (entry.parent / f".{entry.name}.log").read_text()


@pytest.mark.parametrize("file", sorted(WANTED))
def test_a_first_start_reads_the_variables_from_the_cut_out_as_the_full_parse_does(
        file: str, tmp_path: Path, monkeypatch, capfd) -> None:
    monkeypatch.setenv("COLDPHASE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("COLDPHASE_A2L_SCAN_BYTES", "0")
    path = tmp_path / file  # a copy: the process's in-memory cache knows the corpus path
    path.write_bytes((CORPUS / file).read_bytes())
    (tmp_path / "xcp_14.aml").write_bytes((CORPUS / "xcp_14.aml").read_bytes())
    cut = load_a2l(path, WANTED[file])
    assert cut.partial and "parsed in the background" in capfd.readouterr().err
    entry = next((tmp_path / "cache" / "a2l").glob(".*.building")).name[1:-len(".building")]
    _wait_for_background(tmp_path / "cache" / "a2l" / entry)
    check = json.loads((tmp_path / "cache" / "a2l" / entry / CHECK_NAME).read_text())
    assert check == {"names": WANTED[file], "mismatches": []}

    full = load_a2l(path, WANTED[file])  # the next start: the full cache, not partial
    assert not full.partial
    for name in WANTED[file]:
        assert _read(cut, name) == _read(full, name), name
    assert (cut.events, cut.transports) == (full.events, full.transports)

    (full.cache_entry / CHECK_NAME).write_text(json.dumps({"names": ["Gear"], "mismatches": ["Gear"]}))
    open_a2l(path)
    assert "warning: an earlier first start read Gear from a cut-out" in capfd.readouterr().err


def test_the_cut_out_keeps_what_the_blocks_refer_to_and_drops_the_rest() -> None:
    text = (CORPUS / "structures.a2l").read_bytes()
    cut = cut_a2l(text, ["params.delay_us"], CORPUS)
    kept = {(b.kind.decode(), b.name.decode()) for b in module_blocks(cut)}
    assert {("INSTANCE", "params"), ("TYPEDEF_STRUCTURE", "T_params"), ("TYPEDEF_MEASUREMENT", "T_delay"),
            ("TYPEDEF_MEASUREMENT", "T_flags"), ("COMPU_METHOD", "Delay_us"), ("MOD_PAR", ""),
            ("IF_DATA", "XCP")} <= kept
    assert not kept & {("INSTANCE", "axes"), ("TYPEDEF_STRUCTURE", "T_point"), ("MEASUREMENT", "loop_delay")}
    assert f'/include "{CORPUS.resolve() / "xcp_14.aml"}"'.encode() in cut


def test_a_block_structure_the_scan_does_not_understand_is_a_scan_error() -> None:
    with pytest.raises(ScanError, match="closes"):  # a module-level block left open: the file is parsed whole
        module_blocks(b"/begin PROJECT p /begin MODULE m /begin MEASUREMENT x /begin IF_DATA XCP /end MODULE")
    with pytest.raises(ScanError, match="no complete"):
        module_blocks(b"/begin PROJECT p /begin MODULE m /begin MEASUREMENT x /end MEASUREMENT")


def test_with_an_unwritable_cache_the_cut_out_still_records(tmp_path: Path, monkeypatch, caplog) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("COLDPHASE_CACHE_DIR", str(blocker))
    monkeypatch.setenv("COLDPHASE_A2L_SCAN_BYTES", "0")
    for name in ("arrays.a2l", "xcp_14.aml"):
        (tmp_path / name).write_bytes((CORPUS / name).read_bytes())
    a2l = load_a2l(tmp_path / "arrays.a2l", ["Odometer"])
    assert a2l.partial and a2l.measurement("Odometer").address == 0x1400
    assert "no writable cache folder" in caplog.text
    a2l.db.close()
    shutil.rmtree(a2l.cache_entry.parent)  # the cut-out's temporary folder: no background parse removes it


# Two layouts of public A2Ls the cut-out misread (their repositories give no license, so these are written
# after them, not copied): jasontaotao/a2l-editor's samples/BmsModel.a2l (Embedded Coder) comments each
# field, the name included; roblamoreaux/OpenECU's LaforgeTestApp_CCU_tool_generic.a2l names a MEASUREMENT
# per array element, and its COMPU_METHOD after it, brackets and digits after a dot included.
COMMENTED_AND_BRACKETED = b'''ASAP2_VERSION 1 61
/begin PROJECT P ""
/begin MODULE M ""
/begin MEASUREMENT
/* Name                   */      BMU_RealSOH
/* Long Identifier        */      "state of health"
/* Data type              */      UBYTE
/* Conversion method      */      BMS_CM_uint8
/* Resolution (Not used)  */      0
/* Accuracy (Not used)    */      0
/* Lower Limit            */      0
/* Upper Limit            */      255
ECU_ADDRESS                       0x0010 /* @ECU_Address@BMU_RealSOH@ */
/end MEASUREMENT
/begin COMPU_METHOD
/* Name of CompuMethod    */      BMS_CM_uint8
/* Long identifier        */      ""
/* Conversion Type        */      LINEAR
/* Format                 */      "%3.0"
/* Units                  */      "%"
/* Coefficients           */      COEFFS_LINEAR 0.5 0
/end COMPU_METHOD
/begin MEASUREMENT log[2].err91 "" UWORD CU_LOG[2].93 0 0 0 65535
  ECU_ADDRESS 0x20
/end MEASUREMENT
/begin COMPU_METHOD CU_LOG[2].93 "" LINEAR "%5.1" "A" COEFFS_LINEAR 0.1 -5 /end COMPU_METHOD
/begin MEASUREMENT Id[5] "" UBYTE CU_ID[5] 0 0 0 255 ECU_ADDRESS 0x30 /end MEASUREMENT
/begin COMPU_METHOD CU_ID[5] "" LINEAR "%3.0" "" COEFFS_LINEAR 2 1 /end COMPU_METHOD
/end MODULE
/end PROJECT
'''


def test_names_after_comments_and_with_brackets_are_cut_out(tmp_path: Path, monkeypatch) -> None:
    blocks = {(b.kind, b.name) for b in module_blocks(COMMENTED_AND_BRACKETED)}
    assert (b"MEASUREMENT", b"BMU_RealSOH") in blocks and (b"COMPU_METHOD", b"CU_LOG[2].93") in blocks
    names = ["BMU_RealSOH", "log[2].err91", "Id[5]"]
    cut = cut_a2l(COMMENTED_AND_BRACKETED, names, tmp_path)
    kept = {(b.kind, b.name) for b in module_blocks(cut)}
    assert {(b"COMPU_METHOD", b"BMS_CM_uint8"), (b"COMPU_METHOD", b"CU_LOG[2].93"),
            (b"COMPU_METHOD", b"CU_ID[5]")} <= kept
    path = tmp_path / "ecu.a2l"
    path.write_bytes(COMMENTED_AND_BRACKETED)
    monkeypatch.setenv("COLDPHASE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("COLDPHASE_A2L_SCAN_BYTES", "0")
    partial = load_a2l(path, wanted=names)
    assert partial.partial
    physical = [float(partial.measurement(n).to_physical([100])[0]) for n in names]
    assert physical == [50.0, 5.0, 201.0]
    entry = next((tmp_path / "cache" / "a2l").glob(".*.building")).name[1:-len(".building")]
    _wait_for_background(tmp_path / "cache" / "a2l" / entry)
    check = json.loads((tmp_path / "cache" / "a2l" / entry / CHECK_NAME).read_text())
    assert check == {"names": names, "mismatches": []}
