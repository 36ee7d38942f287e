"""Files other tools wrote, from public repositories beyond the shared corpus (issue: foreign files, round 37).

Each test writes the smallest file that shows what a real file showed, in the bytes its writer lays
down (no fetched file is copied here):

- a Git LFS pointer where the log or MDF file should be (CSS Electronics' mdf4-converters, asammdf's
  old test/data and a BMW E65 repository keep their logs in LFS: a clone without git-lfs holds
  three lines of text under the log's name);
- a BLF of J1708 objects (Vector BLF's ``test_J1708Message.blf``): types 55 and 56 sit among LIN's
  numbers and were named LIN; LIN's checksum-info objects (type 42) were "type 42";
- a CANoe 8.2 ASC saved as ``Log1.log`` (a BMW E65 log): python-can takes a ``.log`` for candump's
  and refused it on its first line; a PEAK trace renamed ``.log`` likewise;
- a Microchip CAN BUS Analyzer log named ``.log`` (SavvyCAN's examples): named in its one-line refusal.
"""

from __future__ import annotations

import subprocess
import sys

import can
import pytest

from coldphase.errors import BadInputError
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED
from coldphase.runfile import read_run

LFS_POINTER = ("version https://git-lfs.github.com/spec/v1\n"
               "oid sha256:4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393\nsize 3402392\n")


@pytest.mark.parametrize("name", ["Log1.blf", "00000001.MF4", "meas.mdf", "trace.trc", "can.log", "can.asc.gz"])
def test_a_git_lfs_pointer_in_place_of_the_file_is_refused_naming_it(tmp_path, name):
    path = tmp_path / name
    path.write_text(LFS_POINTER)
    with pytest.raises(BadInputError) as refused:
        read_run(path)
    assert str(refused.value) == (f"{path}: a Git LFS pointer to a file of 3402392 bytes, not the file itself: "
                                  "fetch it with 'git lfs pull' in its clone")


def test_the_user_sees_the_lfs_pointer_in_one_line_with_exit_3(tmp_path):
    path = tmp_path / "Log1.blf"
    path.write_text(LFS_POINTER)
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "channels", str(path)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 3 and "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [f"postproc: error: {path}: a Git LFS pointer to a file of "
                                                "3402392 bytes, not the file itself: fetch it with 'git lfs pull' "
                                                "in its clone"]


def _blf_of_objects(path, object_type: int, count: int) -> None:
    """A BLF from python-can's writer (containers uncompressed), its CAN_MESSAGE objects retyped: the
    walk counts objects by their headers, as Vector's binlog lays them down."""
    with can.BLFWriter(path, compression_level=0) as writer:
        for k in range(count):
            writer.on_message_received(can.Message(timestamp=1.0 + k, arbitration_id=0x100, data=b"\x01\x02"))
    data = bytearray(path.read_bytes())
    retyped, start = 0, data.find(b"LOBJ", 144 + 16)  # past the file header and the first container's header
    while start >= 0:
        if int.from_bytes(data[start + 12:start + 16], "little") == 1:
            data[start + 12:start + 16] = object_type.to_bytes(4, "little")
            retyped += 1
        start = data.find(b"LOBJ", start + 16)
    assert retyped == count
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("object_type, name", [(55, "J1708"), (56, "J1708"), (42, "LIN"), (57, "LIN"),
                                               (29, "FlexRay"), (113, "ARINC 429"), (90, "serial")])
def test_a_blf_without_can_frames_names_each_bus_by_vectors_object_types(tmp_path, object_type, name):
    path = tmp_path / "bus.blf"
    _blf_of_objects(path, object_type, 2)
    with pytest.raises(BadInputError) as refused:
        read_run(path)
    assert str(refused.value) == f"{path}: a BLF with 2 objects, none a CAN frame: 2 {name}"


# As CANoe 8.2 writes an ASC (German weekday and month, "no internal events logged", an error frame
# with a tab), here saved as Log1.log: the lines of a BMW E65's log, shortened.
CANOE_82_ASC = (
    "date Fre Dez 17 22:14:20 2021\n"
    "base hex  timestamps absolute\n"
    "no internal events logged\n"
    "// version 8.2.0\n"
    "  12.888156 2  ErrorFrame\tECC: 10100010\n"
    "  12.903422 2  3B4             Rx   d 8 4B 03 09 53 FE 1C 02 00  Length = 224000 BitCount = 116 ID = 948\n"
    "  12.909682 1  4F0             Rx   d 8 70 01 FE FF FF FF FF FF  Length = 240000 BitCount = 124 ID = 1264\n"
    "  12.919639 2  130             Rx   d 5 00 01 34 34 63  Length = 174000 BitCount = 91 ID = 304\n"
    "  12.929140 1  18EBFF00x       Rx   d 3 01 A0 0F  Length = 174000 BitCount = 91 ID = 418119424x\n")


def test_a_canoe_asc_saved_as_dot_log_reads_as_the_same_asc(tmp_path):
    (tmp_path / "Log1.log").write_text(CANOE_82_ASC)
    (tmp_path / "Log1.asc").write_text(CANOE_82_ASC)
    log, asc = read_run(tmp_path / "Log1.log"), read_run(tmp_path / "Log1.asc")
    assert log.notes[0] == ("Log1.log holds a Vector ASC log (its 'date' and 'base' header lines), not candump "
                            "-l's '(time) interface id#data': read as ASC")
    assert log.notes[1:] == asc.notes and log.complete
    assert log.frames.arbitration_id.tolist() == asc.frames.arbitration_id.tolist() == [0, 0x3B4, 0x4F0, 0x130,
                                                                                          0x18EBFF00]
    assert log.frames.timestamp_ns.tolist() == asc.frames.timestamp_ns.tolist()
    assert (log.frames.flags & FLAG_ERROR).tolist() == [FLAG_ERROR, 0, 0, 0, 0]
    assert (log.frames.flags[1:] & FLAG_EXTENDED).tolist() == [0, 0, 0, FLAG_EXTENDED]
    assert log.frames.channel.tolist() == [1, 1, 0, 1, 0]  # python-can's ASC channel: the log's, less one
    assert bytes(log.frames.data[3, :5]) == bytes.fromhex("0001343463")
    assert abs(int(log.frames.timestamp_ns[1] - log.frames.timestamp_ns[0]) - 15_266_000) < 1_000  # float s


def test_a_peak_trace_renamed_dot_log_reads_as_the_trace(tmp_path):
    trace = (";$FILEVERSION=1.1\n;$STARTTIME=45000.5\n;\n"
             "     1)      1000.0  Rx         0300  2  01 02\n     2)      1002.5  Rx     18FEF100  1  03\n")
    (tmp_path / "kona.log").write_text(trace)
    (tmp_path / "kona.trc").write_text(trace)
    log, trc = read_run(tmp_path / "kona.log"), read_run(tmp_path / "kona.trc")
    assert log.notes[0].startswith("kona.log holds a PEAK trace (its ';$FILEVERSION' header)")
    assert log.frames.arbitration_id.tolist() == trc.frames.arbitration_id.tolist() == [0x300, 0x18FEF100]
    assert log.frames.timestamp_ns.tolist() == trc.frames.timestamp_ns.tolist()
    assert abs(int(log.frames.timestamp_ns[1] - log.frames.timestamp_ns[0]) - 2_500_000) < 1_000  # ms offsets


def test_a_candump_log_is_still_read_as_candump(tmp_path):
    path = tmp_path / "can.log"
    path.write_text("(1581670628.161550) can0 123#\n(1581670628.161750) can1 123#12\n")
    run = read_run(path)
    assert run.notes == [] and run.frames.channel.tolist() == [0, 1] and run.frames.dlc.tolist() == [0, 1]


def test_a_microchip_analyzer_log_named_dot_log_is_refused_naming_the_tool(tmp_path):
    path = tmp_path / "MicrochipLog.log"  # as SavvyCAN's examples/MicrochipLog.log begins
    path.write_text("//---------------------------------\nMicrochip Technology Inc.\nCAN BUS Analyzer\n"
                    "SavvyCAN Exporter\nLogging Started: 23/9/2015 22:17:43\n")
    with pytest.raises(BadInputError, match="a Microchip CAN BUS Analyzer log .* python-can reads no Microchip"):
        read_run(path)


def test_the_benchmark_compares_an_asc_saved_as_dot_log_with_python_cans_asc_reader(tmp_path):
    from tests.helpers.benchmarks import load_benchmark

    bench = load_benchmark("bench_foreign")
    (tmp_path / "Log1.log").write_text(CANOE_82_ASC)
    [row] = bench.compare_file(tmp_path / "Log1.log", tmp_path)
    assert (row.kind, row.verdict, row.equal, row.total, row.unmatched) == ("ASC .log", "ok", 5, 5, 0)
