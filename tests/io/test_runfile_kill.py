"""A recorder killed with SIGKILL loses only what it had not flushed: real processes, real files."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from tests.helpers.paths import REPO
from tests.helpers.runfile_synth import assert_frames_equal, frames, signals

from coldphase.errors import BadInputError
from coldphase.runfile import open_writer, read_run

FLUSHES, PER_FLUSH = 5, 4_000


def _record_and_kill(path: Path) -> None:
    child = subprocess.Popen([sys.executable, "-m", "tests.helpers.runfile_child", str(path), str(FLUSHES),
                              str(PER_FLUSH)], stdout=subprocess.PIPE, text=True, cwd=REPO)
    try:
        lines = []
        for line in child.stdout:
            lines.append(line.strip())
            if line.strip() == "pending":
                break
        assert lines[-2:] == [f"flushed {FLUSHES * PER_FLUSH}", "pending"], lines
    finally:
        child.kill()  # SIGKILL: no close, no atexit, no finally in the child
        child.wait(timeout=10)
    assert child.returncode == -9


def _expected() -> tuple:
    flushed = FLUSHES * PER_FLUSH
    return frames(PER_FLUSH * (FLUSHES + 1), seed=11).take(slice(0, flushed)), \
        signals(10 * (FLUSHES + 1), seed=11)["10ms"]


def _daq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "daq.cli", *args], capture_output=True, text=True, timeout=120)


def test_killed_mcap_recorder_keeps_everything_flushed(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    _record_and_kill(path)
    want, fast = _expected()

    run = read_run(path)
    assert not run.complete and run.notes
    assert_frames_equal(run.frames, want)
    assert len(run.signals["10ms"]) == 10 * FLUSHES
    assert run.signals["10ms"].values.tolist() == fast.values[:10 * FLUSHES].tolist()
    assert run.metadata["test"]["test"]["cycle"] == "FTP-75" and "vehicle.dbc" in run.attachments

    result = _daq("recover", str(path))
    assert result.returncode == 0, result.stderr
    assert f"recovered {FLUSHES * PER_FLUSH} frames and {10 * FLUSHES * 5} signal values" in result.stdout
    rebuilt = read_run(path)
    assert rebuilt.complete and rebuilt.notes == []
    assert_frames_equal(rebuilt.frames, want)
    assert (tmp_path / "killed.unclosed.mcap").exists()  # the original is kept


def test_killed_mf4_recorder_keeps_its_journal_and_recover_builds_the_mf4(tmp_path: Path) -> None:
    path = tmp_path / "killed.mf4"
    _record_and_kill(path)
    want, _ = _expected()
    assert not path.exists() and (tmp_path / "killed.mf4.journal.mcap").exists()

    run = read_run(path)  # reads the journal
    assert not run.complete and "not closed" in run.notes[0]
    assert_frames_equal(run.frames, want)
    with pytest.raises(BadInputError, match="daq recover"):
        open_writer(path)  # a new recording must not write over the journal

    result = _daq("recover", str(path))
    assert result.returncode == 0, result.stderr
    assert f"recovered {FLUSHES * PER_FLUSH} frames" in result.stdout
    assert not (tmp_path / "killed.mf4.journal.mcap").exists()
    rebuilt = read_run(path)
    assert rebuilt.complete
    assert_frames_equal(rebuilt.frames, want)
    assert rebuilt.metadata["test"]["test"]["cycle"] == "FTP-75"


@pytest.mark.parametrize("name", ["closed.mcap", "closed.mf4"])
def test_recover_leaves_a_closed_file_alone(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    with open_writer(path) as writer:
        writer.write_frames(frames(10))
    before = path.read_bytes()
    result = _daq("recover", str(path))
    assert result.returncode == 0 and "nothing to recover" in result.stdout
    assert path.read_bytes() == before
