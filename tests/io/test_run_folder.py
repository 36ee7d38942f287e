"""A folder of one recording's split files read as one run (coldphase/runfile/folder.py): a real CANedge
session of two splits, files of several formats named against their time order, and what cannot be joined."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coldphase.errors import BadInputError
from coldphase.records import FrameBatch, SignalBatch
from coldphase.runfile import open_writer, read_run, sheet_of_run

SESSION = Path(__file__).with_name("canedge_split") / "00001089"
T0 = 1_700_000_000 * 10**9


def _frames(start_s: float, count: int, period_s: float = 0.01) -> FrameBatch:
    stamps = T0 + np.rint((start_s + np.arange(count) * period_s) * 1e9).astype(np.int64)
    data = np.zeros((count, 8), np.uint8)
    data[:, 0] = np.arange(count) % 256
    return FrameBatch(stamps, np.zeros(count, np.uint8), np.full(count, 0x123, np.uint32), np.zeros(count, np.uint8),
                      np.full(count, 8, np.uint8), data)


def _samples(start_s: float, count: int, names: list[str]) -> SignalBatch:
    stamps = T0 + np.rint((start_s + np.arange(count) * 0.1) * 1e9).astype(np.int64)
    values = np.column_stack([np.arange(count) + 100.0 * k for k in range(len(names))])
    return SignalBatch("100ms", names, stamps, values, ["degC"] * len(names))


def _write(path: Path, frames: FrameBatch, samples: SignalBatch | None = None) -> Path:
    with open_writer(path, recorder={"name": "tests"}) as writer:
        writer.write_frames(frames)
        if samples is not None:
            writer.write_signals(samples)
    return path


def test_a_canedge_session_reads_as_its_two_splits_back_to_back():
    splits = [read_run(path) for path in sorted(SESSION.glob("*.MF4"))]
    joined = read_run(SESSION)
    assert len(joined.frames) == sum(len(s.frames) for s in splits) == 7611
    for column in ("timestamp_ns", "arbitration_id", "channel", "flags", "dlc"):
        np.testing.assert_array_equal(getattr(joined.frames, column),
                                      np.concatenate([getattr(s.frames, column) for s in splits]))
    assert np.all(np.diff(joined.frames.timestamp_ns) >= 0)
    # the second split begins where the first ends: one logger's clock, 0.1 s between them
    assert 0 < splits[1].frames.timestamp_ns[0] - splits[0].frames.timestamp_ns[-1] < 10**9
    assert joined.metadata["recorder"]["serial number"] == "2F6913DB"
    heard: list[tuple[str, float]] = []
    read_run(SESSION, lambda what, fraction: heard.append((what, fraction)))  # an hour of splits takes a while
    assert heard == [("reading 00000001-63BEF5CD.MF4", 0.0), ("reading 00000002-63BEFDF9.MF4", 0.5)]
    assert any("2 file(s) joined in time order (00000001-63BEF5CD.MF4 ... 00000002-63BEFDF9.MF4)" in n
               for n in joined.notes)


def test_files_join_in_time_order_whatever_their_names_and_formats(tmp_path):
    folder = tmp_path / "session"
    folder.mkdir()
    _write(folder / "b.mcap", _frames(0.0, 500), _samples(0.0, 50, ["oil", "coolant"]))
    _write(folder / "a.mf4", _frames(5.0, 500), _samples(5.0, 50, ["oil", "coolant"]))
    (folder / "notes.txt").write_text("a lab's own notes: not a run file")
    run = read_run(folder)
    assert len(run.frames) == 1000
    np.testing.assert_array_equal(run.frames.data[:, 0], np.tile(np.arange(500) % 256, 2))
    assert np.all(np.diff(run.frames.timestamp_ns) > 0)
    batch = run.signals["100ms"]
    assert batch.names == ["oil", "coolant"] and len(batch) == 100
    np.testing.assert_allclose(batch.column("oil"), np.concatenate([np.arange(50.0), np.arange(50.0)]))
    assert "(b.mcap ... a.mf4)" in run.notes[0]


def test_a_variable_one_file_lacks_is_nan_there(tmp_path):
    _write(tmp_path / "1.mcap", _frames(0.0, 10), _samples(0.0, 10, ["oil"]))
    _write(tmp_path / "2.mcap", _frames(1.0, 10), _samples(1.0, 10, ["oil", "coolant"]))
    batch = read_run(tmp_path).signals["100ms"]
    assert batch.names == ["oil", "coolant"]
    np.testing.assert_array_equal(batch.column("oil"), np.concatenate([np.arange(10.0), np.arange(10.0)]))
    coolant = batch.column("coolant")
    assert np.isnan(coolant[:10]).all() and np.array_equal(coolant[10:], np.arange(10.0) + 100.0)


def test_a_pause_between_files_is_named(tmp_path):
    _write(tmp_path / "cold.mcap", _frames(0.0, 100))
    _write(tmp_path / "hot.mcap", _frames(601.0, 100))
    assert "pauses: 10 min before hot.mcap" in read_run(tmp_path).notes[0]


def test_files_of_two_tests_are_refused(tmp_path):
    _write(tmp_path / "preconditioning.mcap", _frames(0.0, 100))
    _write(tmp_path / "test.mcap", _frames(14 * 3600.0, 100))  # the next morning, after the cold soak
    with pytest.raises(BadInputError, match=r"14\.0 h pass between preconditioning\.mcap and test\.mcap"):
        read_run(tmp_path)
    (tmp_path / "preconditioning.mcap").unlink()
    with open_writer(tmp_path / "fast.mcap", recorder={"name": "tests", "time_scale": 10}) as writer:
        writer.write_frames(_frames(14 * 3600.0 + 60.0, 100))  # a simulator's run at 10 x beside a car's
    with pytest.raises(BadInputError, match="recorded at other time scales"):
        read_run(tmp_path)


def test_the_same_time_twice_is_refused_naming_both_files(tmp_path):
    _write(tmp_path / "run.mcap", _frames(0.0, 1000))
    shutil.copy(tmp_path / "run.mcap", tmp_path / "copy.mcap")
    with pytest.raises(BadInputError, match=r"run\.mcap and copy\.mcap cover the same 10\.0 s"):
        read_run(tmp_path)


def test_a_file_inside_an_earlier_ones_time_is_refused_however_many_files_lie_between(tmp_path):
    _write(tmp_path / "long.mcap", _frames(0.0, 10_000))  # 100 s
    _write(tmp_path / "short.mcap", _frames(20.0, 100))  # inside it
    _write(tmp_path / "later.mcap", _frames(50.0, 100))  # inside it too, after the short one
    with pytest.raises(BadInputError, match=r"short\.mcap and long\.mcap cover the same"):
        read_run(tmp_path)
    (tmp_path / "short.mcap").unlink()
    with pytest.raises(BadInputError, match=r"later\.mcap and long\.mcap cover the same"):
        read_run(tmp_path)


def test_a_small_overlap_is_left_to_the_loader(tmp_path):
    _write(tmp_path / "1.mcap", _frames(0.0, 100))
    _write(tmp_path / "2.mcap", _frames(0.5, 100))  # 0.5 s of jitter between two buses' files
    assert len(read_run(tmp_path).frames) == 200


def test_split_logs_without_a_date_are_refused_unless_their_clock_runs_on(tmp_path):
    for k in range(2):  # each counts from its own start, as a PCAN trace without $STARTTIME does
        frames = _frames(0.0, 10)
        frames.timestamp_ns -= T0
        _write(tmp_path / f"trace_{k}.mcap", frames)
    with pytest.raises(BadInputError, match=r"trace_\d\.mcap counts its time stamps from its own start"):
        read_run(tmp_path)
    later = _frames(1.0, 10)  # a logger whose clock was never set, counting on from 1970 across its splits
    later.timestamp_ns -= T0
    _write(tmp_path / "trace_1.mcap", later)
    assert len(read_run(tmp_path).frames) == 20


def test_an_unclosed_recordings_journal_is_named_not_passed_over(tmp_path):
    folder, elsewhere = tmp_path / "test", tmp_path / "elsewhere"
    folder.mkdir(), elsewhere.mkdir()
    _write(folder / "cold.mcap", _frames(0.0, 100))
    journal = folder / "hot.mf4.journal.mcap"  # the MF4 writer's journal (an MCAP), as a crash leaves it
    _write(elsewhere / "hot.mcap", _frames(601.0, 100)).rename(journal)
    with pytest.raises(BadInputError, match=r"hot\.mf4\.journal\.mcap is the journal of a recording that was not "
                                            r"closed: `daq recover"):
        read_run(folder)
    _write(elsewhere / "hot.mf4", _frames(601.0, 100)).rename(folder / "hot.mf4")  # recovered: journal passed over
    assert len(read_run(folder).frames) == 200 and journal.is_file()


def test_what_a_folder_cannot_be_is_one_line(tmp_path):
    (tmp_path / "config-01.09.json").write_text("{}")
    with pytest.raises(BadInputError, match="a folder without a run file in it"):
        read_run(tmp_path)
    shutil.copy(SESSION / "00000001-63BEF5CD.MF4", tmp_path / "00000003-643E54EA.MFC")
    with pytest.raises(BadInputError, match="compressed by the logger"):
        read_run(tmp_path)


def test_the_test_sheet_is_beside_the_folder_or_inside_it(tmp_path):
    folder = tmp_path / "00001089"
    shutil.copytree(SESSION, folder)
    assert sheet_of_run(folder) is None
    (folder / "ftp75.test.toml").write_text("[bags]\nphase1_fuel_g = 300.0\n")
    assert read_run(folder).metadata["test"]["bags"]["phase1_fuel_g"] == 300.0
    (folder / "other.test.toml").write_text("[bags]\nphase1_fuel_g = 1.0\n")
    with pytest.raises(BadInputError, match="holds 2 test sheets"):
        read_run(folder)
    (tmp_path / "00001089.test.toml").write_text("[bags]\nphase1_fuel_g = 310.0\n")
    assert read_run(folder).metadata["test"]["bags"]["phase1_fuel_g"] == 310.0


def test_the_command_line_reads_a_folder_and_refuses_one_in_one_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "channels", str(SESSION)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    said = done.stdout + done.stderr
    assert "2 file(s) joined in time order" in said and "7611 CAN frames" in said
    _write(tmp_path / "run.mcap", _frames(0.0, 1000))
    shutil.copy(tmp_path / "run.mcap", tmp_path / "copy.mcap")
    refused = subprocess.run([sys.executable, "-m", "postproc.cli", "channels", str(tmp_path)], capture_output=True,
                             text=True, timeout=120)
    assert refused.returncode == 3 and refused.stderr.count("\n") == 1 and "cover the same" in refused.stderr


def test_a_batch_pattern_ending_in_a_slash_takes_each_session_folder_as_one_run(tmp_path):
    from postproc.batch.runs import find_runs

    device = tmp_path / "LOG" / "2F6913DB"
    shutil.copytree(SESSION, device / "00001089")
    (device / "00001090").mkdir()
    _write(device / "00001090" / "00000001.mcap", _frames(0.0, 10))
    (device / "device.json").write_text("{}")
    sessions = find_runs([f"{device}/*/"])
    assert [r.path.name for r in sessions] == ["00001089", "00001090"]
    assert sessions[0].size == sum(p.stat().st_size for p in SESSION.glob("*.MF4"))
    files = find_runs([f"{device}/*/*.MF4"])  # without the slash, files as before
    assert [r.path.name for r in files] == ["00000001-63BEF5CD.MF4", "00000002-63BEFDF9.MF4"]
