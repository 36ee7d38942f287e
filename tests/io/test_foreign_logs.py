"""CAN logs other tools wrote, read as python-can reads them, and what python-can's readers skip quietly
(issue 26, item 5): a BLF cut inside a container, error frames of objects or lines python-can drops,
payloads longer or shorter than their frame holds, and files that hold no CAN frame.

The shared corpus (``../shared/data/foreign``, or ``$COLDPHASE_SHARED/data/foreign``) is not part of the
repository: the tests that read it are skipped with the reason without it. The text logs are
written here, as candump and PCAN-View write them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.helpers.benchmarks import load_benchmark

from coldphase.codec import load_dbc
from coldphase.errors import BadInputError
from coldphase.records import FLAG_ERROR
from coldphase.runfile import read_run
from postproc.pipeline.decode import decode

bench = load_benchmark("bench_foreign")

DATA = bench.data_dir()
BLF_TESTS = DATA / "vector_blf" / "src" / "Vector" / "BLF" / "tests" / "unittests"
needs_shared = pytest.mark.skipif(not DATA.is_dir(), reason=f"no shared foreign files at {DATA} "
                                                            f"(set {bench.ENV} to the folder)")
ACCEPTED = {"ok", "ok (python-can stops early)", "refused"}


def _errors(path: Path) -> int:
    return int(np.count_nonzero(read_run(path).frames.flags & FLAG_ERROR))


@needs_shared
def test_every_shared_can_log_reads_as_python_can_reads_it_or_is_refused_in_one_line():
    rows = [row for path in bench.files(DATA, "can") for row in bench.compare_file(path, DATA)]
    assert len(rows) >= 70  # BLF, ASC, TRC and candump files of the shared corpus
    wrong = [(r.path, r.verdict, r.result(), r.first_difference) for r in rows if r.verdict not in ACCEPTED]
    assert wrong == []
    assert all("\n" not in r.refused and "Traceback" not in r.refused for r in rows)
    compared = [r for r in rows if not r.refused]
    assert sum(r.total for r in compared) > 20_000 and sum(r.equal for r in compared) == sum(r.total for r in compared)


@needs_shared
@pytest.mark.parametrize("name", ["FileWithTruncatedUncompressedLogContainer.blf", "FileWithTruncatedCanMessage.blf",
                                  "FileWithTruncatedCompressedLogContainer.blf"])
def test_a_blf_cut_inside_a_container_is_incomplete_by_its_object_count(name):
    run = read_run(BLF_TESTS / "errors" / name)
    assert len(run.frames) == 1 and not run.complete
    assert any("1 of the 2 objects its header counts, 1 lost" in note for note in run.notes), run.notes


@needs_shared
@pytest.mark.parametrize("name, errors", [("events_from_binlog/test_CanErrorFrame.blf", 2),
                                          ("events_from_binlog/test_CanFdErrorFrame64.blf", 2),
                                          ("events_from_converter/test_CanErrorFrame.blf", 1),
                                          ("events_from_binlog/test_CanErrorFrameExt.blf", 2)])
def test_blf_error_objects_python_can_drops_are_error_frames(name, errors):
    run = read_run(BLF_TESTS / name)
    assert len(run.frames) == errors and _errors(BLF_TESTS / name) == errors
    decoded = decode(run.frames, {}, load_dbc(), int(run.frames.timestamp_ns[0]))
    assert decoded.quality.error_frames == errors


@needs_shared
@pytest.mark.parametrize("name, holds", [
    ("events_from_converter/test_LinMessage2.blf", "a BLF with 1 object, none a CAN frame: 1 LIN"),
    ("events_from_converter/test_EthernetFrame.blf", "a BLF with 1 object, none a CAN frame: 1 Ethernet"),
    ("events_from_binlog/test_CanDriverError.blf", "a BLF with 2 objects, none a CAN frame: 2 driver error"),
    ("events_from_converter/test_GlobalMarker.blf", "a BLF with 1 object, none a CAN frame: 1 marker"),
])
def test_a_valid_blf_without_can_frames_says_what_it_holds(name, holds):
    with pytest.raises(BadInputError) as refused:
        read_run(BLF_TESTS / name)
    assert holds in str(refused.value) and "\n" not in str(refused.value)


@needs_shared
def test_can_messages_outside_any_container_are_read_with_a_note():
    run = read_run(BLF_TESTS / "errors" / "FileWithoutLogContainers.blf")
    assert len(run.frames) == 2 and run.complete  # python-can's reader reads none of them
    assert run.notes == ["2 CAN frames outside any log container, which python-can's reader skips, read"]


def test_a_long_candump_payload_is_noted_and_an_error_line_loses_nothing(tmp_path):
    log = tmp_path / "car.log"
    log.write_text("(1700000000.000100) can0 0C8#F000000000000000\n"
                   "(1700000000.000200) can0 064#F001FFFFFFFFFFFFFFFF\n"
                   "(1700000000.000300) can0 ERROR\n\n"
                   "(1700000000.000400) can0 1F4#01020304\n"
                   "(1700000000.000500) can1 123##1000102030405060708090A\n")
    run = read_run(log)
    assert len(run.frames) == 5 and _errors(log) == 1  # python-can's reader stops at the ERROR line
    assert run.frames.lengths().tolist() == [8, 8, 0, 4, 12]
    assert run.frames.channel.tolist() == [0, 0, 0, 0, 1]
    assert any("1 frames carry more payload than their frame type holds" in n and "10 bytes in the log, 8 kept" in n
               for n in run.notes), run.notes
    assert any("1 frames carry a payload of no CAN FD size" in n and "11 bytes in the log, 12 kept" in n
               for n in run.notes), run.notes


def test_candump_screen_output_is_refused_naming_it(tmp_path):
    log = tmp_path / "screen.log"
    log.write_text("  can0  0C8   [8]  F0 00 00 00 00 00 00 00\n  can0  1F4   [4]  01 02 03 04\n")
    with pytest.raises(BadInputError, match="screen output .* not the log candump -l writes"):
        read_run(log)


BUSMASTER_LOG = ("***BUSMASTER Ver 3.2.0***\n***PROTOCOL CAN***\n***NOTE: PLEASE DO NOT EDIT THIS DOCUMENT***\n"
                 "***[START LOGGING SESSION]***\n***START DATE AND TIME 19:1:2023 13:17:43:000***\n"
                 "13:17:43:1234 Rx 1 0x1DC s 4 02 00 00 2C\n")
CANHACKER_TRACE = ("@ TEXT @ 3 @ 64 @ 0 @ 10094 @ 20672 @ 00:00:20.672 @\r"
                   "15,316000\t1\t00000004\t30B\t8\t10 2E 02 00 08 00 00 14\t00000000\t .      \r")


@pytest.mark.parametrize("name, text, match", [
    ("vsslog.log", BUSMASTER_LOG, "a BUSMASTER log .* not candump -l's"),  # as a Civic's in ElDominio/CANBUSlogs
    ("atlas.trc", CANHACKER_TRACE, "a CANHacker trace .* not PEAK's TRC")])  # as rusefi/can-log-tools' atlas.trc
def test_another_tools_text_log_under_our_suffix_is_refused_naming_the_tool(tmp_path, name, text, match):
    log = tmp_path / name
    log.write_text(text)
    with pytest.raises(BadInputError, match=match):
        read_run(log)


TRC_11 = """;$FILEVERSION=1.1
;$STARTTIME=45000.5
;
;   Message Number
;---+--   ----+----  --+--  ----+---  +  -+ -- -- -- -- -- -- --
     1)      1000.0  Rx         0300  2  01 02
     2)      1001.5  Error      0008  4  00 19 08 08
     3)      1002.0  Rx         0300  2  03 04
"""
TRC_10 = """;##########################################################################
;----+- ---+--- ----+--- + -+ -- -- ...
1) 1841 0001 8 00 00 00 00 00 00 00 00
2) 1842 0008 4 ERROR 00 19 08 08
3) 1844 0100 3 RTR
4) 1845 0300 2 01 02
"""
TRC_21 = """;$FILEVERSION=2.1
;$STARTTIME=45000.5
;$COLUMNS=N,O,T,B,I,d,R,L,D
;
1 1000.000 DT 1 0300 Rx - 2 01 02
2 1000.500 ER 2 - Rx - 5 04 00 02 00 00
3 1001.000 DT 1 0300 Rx - 2 03 04
"""


@pytest.mark.parametrize("text, frames, error_at_s, channel", [(TRC_11, 3, 1.0015, 1), (TRC_10, 4, 1.842, 1),
                                                               (TRC_21, 3, 1.0005, 2)])
def test_trc_error_lines_are_error_frames_on_the_traces_clock(tmp_path, text, frames, error_at_s, channel):
    trace = tmp_path / "trace.trc"
    trace.write_text(text)
    run = read_run(trace)
    assert len(run.frames) == frames and run.complete
    row = int(np.flatnonzero(run.frames.flags & FLAG_ERROR)[0])
    start_s = (run.frames.timestamp_ns[0] / 1e9 - 1.0) if text is not TRC_10 else 0.0  # 1st frame at 1000 ms
    assert (run.frames.timestamp_ns[row] / 1e9 - start_s) == pytest.approx(error_at_s, abs=1e-6)
    assert run.frames.channel[row] == channel and run.frames.lengths()[row] == 0
    assert any("1 error frames read from the trace's error lines" in n for n in run.notes)


def test_a_trc_version_python_can_cannot_read_is_refused_naming_it(tmp_path):
    trace = tmp_path / "v12.trc"
    trace.write_text(TRC_11.replace("=1.1", "=1.2"))
    with pytest.raises(BadInputError, match="a TRC of version 1.2, which python-can's reader does not read"):
        read_run(trace)


def test_an_asc_without_its_end_of_header_line_keeps_its_first_frame(tmp_path):
    log = tmp_path / "excerpt.asc"
    log.write_text("base hex  timestamps absolute\n   1.000000 1  123             Rx   d 2 01 02\n"
                   "   2.000000 1  124             Rx   d 1 03\n")
    run = read_run(log)
    assert run.frames.arbitration_id.tolist() == [0x123, 0x124]
    assert any("a frame python-can's reader skips" in n for n in run.notes)


def test_an_asc_without_can_frames_says_what_it_holds(tmp_path):
    log = tmp_path / "lin.asc"
    log.write_text("date Mon Jan 5 10:00:00.000 am 2026\nbase hex  timestamps absolute\n"
                   "no internal events logged\n   0.073973 Li 2d              Tx       2 00 f0\n"
                   "   1.000000 Comment: 105 a comment\n")
    with pytest.raises(BadInputError, match="an ASC with 2 event lines, none a CAN frame python-can reads: "
                                            "1 LIN, 1 comment"):
        read_run(log)


@pytest.mark.parametrize("keep", [144 + 20, 144 + 40, 144 + 100])
def test_a_blf_cut_in_its_first_container_is_one_line_or_what_it_holds(tmp_path, keep):
    import can

    path = tmp_path / "cut.blf"
    writer = can.BLFWriter(path, compression_level=0)
    for k in range(4):
        writer.on_message_received(can.Message(timestamp=1.7e9 + k, arbitration_id=0x100 + k, data=bytes(8),
                                               is_extended_id=False))
    writer.stop()
    path.write_bytes(path.read_bytes()[:keep])
    try:
        run = read_run(path)
    except BadInputError as refused:
        assert "\n" not in str(refused)
    else:
        assert not run.complete and 0 < len(run.frames) < 4
        assert any("objects its header counts" in note for note in run.notes), run.notes
