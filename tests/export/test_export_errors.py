"""Bad input to ``daq export``: one line on stderr, the exit code of coldphase/errors.py, no file left, the run
untouched."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.helpers.processes import daq

CASES = {
    "unknown signal": (["--to", "csv", "--signals", "EMS_EngSpeed,EngineSpeed"], "out.csv", 5,
                       "no signal 'EngineSpeed'"),
    "start after end": (["--to", "parquet", "--start", "300", "--end", "100"], "out.parquet", 2, "is not before --end"),
    "unknown format": (["--to", "xlsx"], "out.xlsx", 2, "unknown format"),
    "suffix of another format": (["--to", "foxglove"], "out.csv", 2, "written to a .mcap file"),
    "raster on foxglove": (["--to", "foxglove", "--raster", "100ms"], "out.mcap", 2, "keeps every sample"),
    "malformed raster": (["--to", "csv", "--raster", "fast"], "out.csv", 2, "--raster 'fast'"),
    "window past the run": (["--to", "mf4", "--start", "5000"], "out.mf4", 5, "no samples after --start 5000"),
    # past int64 nanoseconds: was an OverflowError's traceback (the command-line sweep)
    "end past any run": (["--to", "csv", "--end", "1e300"], "out.csv", 2, "--end 1e+300: give seconds from the start "
                         "of the run (at most 1e+09)"),
}


@pytest.mark.parametrize("case", CASES)
def test_bad_options_are_one_line_with_their_exit_code_and_leave_no_file(case, us06_run: Path, tmp_path: Path):
    args, name, code, words = CASES[case]
    before = us06_run.read_bytes()
    out = tmp_path / name
    done = daq("export", str(us06_run), str(out), *args)
    assert done.returncode == code, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("daq: error:") and words in lines[0], done.stderr
    assert list(tmp_path.iterdir()) == []  # no output, no partial file, no layout
    assert us06_run.read_bytes() == before


def test_the_run_itself_or_an_existing_file_is_never_overwritten(us06_run: Path, tmp_path: Path):
    before = us06_run.read_bytes()
    done = daq("export", str(us06_run), str(us06_run), "--to", "foxglove", "--force")
    assert done.returncode == 2 and "refusing to overwrite recorded data" in done.stderr
    assert us06_run.read_bytes() == before
    other = tmp_path / "other.mcap"
    other.write_bytes(b"a recording")
    done = daq("export", str(us06_run), str(other), "--to", "foxglove", "--signals", "ESP_VehicleSpeed")
    assert done.returncode == 2 and "give --force" in done.stderr
    assert other.read_bytes() == b"a recording"


def test_a_missing_run_is_bad_input(tmp_path: Path):
    done = daq("export", str(tmp_path / "nothing.mcap"), str(tmp_path / "out.csv"), "--to", "csv")
    assert done.returncode == 3 and "no such file" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_recording_of_a_fast_source_is_stretched_to_vehicle_time_as_the_analysis_does(us06_data, tmp_path: Path):
    """A recording at --time-scale 10 (an MF4, read whole): every export time is t0 + (t - t0) * 10,
    exactly the times postproc analyses, and every frame of a message is still one sample."""
    from coldphase.records import FrameBatch, SignalBatch
    from coldphase.runfile import open_writer
    from daq.export.run_stream import RunStream
    from postproc.pipeline.load import load_run

    frames = us06_data.frames.take(slice(0, 20_000))
    origin = int(frames.timestamp_ns[0])
    fast = FrameBatch(origin + (frames.timestamp_ns - origin) // 10, frames.channel, frames.arbitration_id,
                      frames.flags, frames.dlc, frames.data)
    batch = us06_data.signals["10ms"]
    keep = batch.timestamp_ns < frames.timestamp_ns[-1]
    samples = SignalBatch("10ms", batch.names, origin + (batch.timestamp_ns[keep] - origin) // 10,
                          batch.values[keep], batch.units)
    path = tmp_path / "fast.mf4"
    with open_writer(path, dbc=us06_data.attachments["vehicle.dbc"].decode(),
                     recorder={"recorder": "tests", "time_scale": "10"}) as writer:
        writer.write_frames(fast)
        writer.write_signals(samples)
    stream = RunStream(path)
    blocks = list(stream.blocks({"EMS_EngSpeed", "LambdaAct"}))
    loaded = load_run(path)
    ems = np.concatenate([b.time_ns for b in blocks if b.source == "EMS_1"])
    np.testing.assert_array_equal(ems, loaded.frames.timestamp_ns[loaded.frames.arbitration_id == 0xC0])
    ecu = np.concatenate([b.time_ns for b in blocks if b.source == "10ms"])
    np.testing.assert_array_equal(ecu, loaded.signals["10ms"].timestamp_ns)
    assert abs((ems[-1] - ems[0]) - (frames.timestamp_ns[frames.arbitration_id == 0xC0][-1]
                                     - frames.timestamp_ns[frames.arbitration_id == 0xC0][0])) < 20
