"""A logger's split files as the run: a simulated FTP-75 cut into files of two formats (named against their time
order, as a logger's counters may wrap) gives the report the single file gives, and so does its cold test in a
folder with the hot phase in a file of its own (a logger that powered off in the soak)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coldphase.runfile import open_writer, read_run
from coldphase.runfile.base import RunData
from postproc.report.labels import row_label

CUTS_S = (700.0, 1700.0)  # in phase 2, and in the soak before the hot start


def _write_part(run: RunData, path: Path, start_ns: int, end_ns: int) -> Path:
    """What ``run`` holds in [start_ns, end_ns), as a file of ``path``'s format: one split of a logger."""
    frames = run.frames.take((run.frames.timestamp_ns >= start_ns) & (run.frames.timestamp_ns < end_ns))
    with open_writer(path, dbc=run.attachments["vehicle.dbc"].decode(), test_toml=run.metadata.get("test_toml"),
                     recorder=run.metadata.get("recorder")) as writer:
        for first in range(0, len(frames), 50_000):
            writer.write_frames(frames.take(slice(first, first + 50_000)))
        for batch in run.signals.values():
            rows = (batch.timestamp_ns >= start_ns) & (batch.timestamp_ns < end_ns)
            if rows.any():
                writer.write_signals(batch.rows(rows))
        for event in run.events:
            if start_ns <= int(event["time_ns"]) < end_ns:
                writer.write_event(int(event["time_ns"]), event["kind"], event["detail"])
    return path


@pytest.fixture(scope="module")
def split(ftp_runs, tmp_path_factory) -> dict[str, Path]:
    """The 25 degC run as three splits (``whole``), and its cold test as two splits beside its hot phase."""
    source = ftp_runs[25.0]
    run = read_run(source)
    t0 = int(run.frames.timestamp_ns.min())
    edges = [t0 - 1, *(t0 + int(s * 1e9) for s in CUTS_S), np.iinfo(np.int64).max]
    out = tmp_path_factory.mktemp("split")
    whole, cold = out / "whole", out / "cold"
    whole.mkdir(), cold.mkdir()
    for k, (name, suffix) in enumerate([("00000003", ".mcap"), ("00000001", ".mf4"), ("00000002", ".mcap")]):
        _write_part(run, whole / f"{name}{suffix}", edges[k], edges[k + 1])
        if k < 2:
            _write_part(run, cold / f"{name}{suffix}", edges[k], edges[k + 1])
    sheet = source.with_name(source.name.rsplit(".", 1)[0] + ".test.toml").read_text()
    (whole / "ftp75.test.toml").write_text(sheet)  # inside the folder
    (out / "cold.test.toml").write_text(sheet)  # beside it
    hot = _write_part(run, out / "hot.mcap", edges[2], edges[3])
    return {"source": source, "whole": whole, "cold": cold, "hot": hot}


def _table1(outcome) -> dict[str, float]:
    return {row_label(row, outcome.analysis.cycle): row.increase_pct for row in outcome.derived.table}


def test_three_splits_give_the_single_files_table1(split, analysis_of):
    single, joined = _table1(analysis_of(split["source"])), _table1(analysis_of(split["whole"]))
    assert joined.keys() == single.keys()
    for row, value in single.items():
        assert joined[row] == pytest.approx(value, abs=1e-9), row


def _shares(folder: Path, *args: str) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "report", *args, "--out", str(folder), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads((folder / "summary.json").read_text())["increase_pct"]


def test_a_cold_session_folder_with_its_hot_phase_apart_gives_the_same_shares(split, tmp_path):
    single = _shares(tmp_path / "single", str(split["source"]))
    apart = _shares(tmp_path / "apart", str(split["cold"]), "--hot", str(split["hot"]))
    assert apart.keys() == single.keys()
    for share, value in single.items():
        assert apart[share] == pytest.approx(value, abs=1e-6), share


def test_a_run_spanning_days_is_refused_in_one_line_not_gridded(split, tmp_path):
    """Two tests' frames in one file, 300 days apart: the 10 Hz grid of that would be 260 M rows (minutes and
    gigabytes before anything was said); the loader names the span and the pause instead."""
    run = read_run(split["source"])
    later = run.frames.take(slice(0, 50_000))
    later.timestamp_ns = later.timestamp_ns + 300 * 86_400 * 10**9
    with open_writer(tmp_path / "two_tests.mcap", dbc=run.attachments["vehicle.dbc"].decode(),
                     test_toml=run.metadata.get("test_toml"), recorder=run.metadata.get("recorder")) as writer:
        writer.write_frames(run.frames.take(slice(0, 50_000)))
        writer.write_frames(later)
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "report", str(tmp_path / "two_tests.mcap"),
                           "--out", str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 5 and done.stderr.count("\n") == 1, done.stderr
    assert "span 300.0 days, the longest pause 300.0 days" in done.stderr
