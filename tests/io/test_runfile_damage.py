"""Bad files: one clear BadInputError, or the salvageable part marked incomplete, never
another exception; and never silently wrong frames from a file that says it is complete."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests.helpers.runfile_synth import assert_frames_equal, assert_signals_equal, frames, signals, write_all

from coldphase.errors import BadInputError
from coldphase.runfile import open_writer, read_run, recover_run
from coldphase.runfile.base import RunData

N_FRAMES = 6_000


@lru_cache(maxsize=None)
def _original(suffix: str) -> bytes:
    """A small run with several chunks (a flush every 1,000 frames), attachments, signals."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"run{suffix}"
        with open_writer(path, dbc="VERSION \"\"\n", test_toml="[test]\ncycle = \"FTP-75\"\n") as writer:
            batch, sigs = frames(N_FRAMES, seed=12), signals(600, seed=12)
            for k in range(6):
                write_all(writer, batch.take(slice(k * 1000, (k + 1) * 1000)),
                          {r: s.__class__(r, s.names, s.timestamp_ns[k * len(s) // 6:(k + 1) * len(s) // 6],
                                          s.values[k * len(s) // 6:(k + 1) * len(s) // 6], s.units)
                           for r, s in sigs.items()}, step=1000)
                writer.flush()
        return path.read_bytes()


def _read_bytes(data: bytes, suffix: str) -> RunData | BadInputError:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"damaged{suffix}"
        path.write_bytes(data)
        try:
            return read_run(path)
        except BadInputError as error:
            assert "\n" not in str(error)
            return error


def _check_salvage(result: RunData | BadInputError, suffix: str) -> None:
    if isinstance(result, BadInputError):
        return
    want = frames(N_FRAMES, seed=12)
    if result.complete:
        assert_frames_equal(result.frames, want)
    else:
        assert result.notes, "an incomplete result must say why"
        if suffix == ".mcap" and len(result.frames):  # chunk CRCs: whatever comes back is intact, in order
            kept = np.isin(want.timestamp_ns, result.frames.timestamp_ns)
            assert_frames_equal(result.frames, want.take(kept))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cut=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_mcap_gives_the_prefix_it_holds(cut: float) -> None:
    original = _original(".mcap")
    size = int(cut * len(original))
    result = _read_bytes(original[:size], ".mcap")
    if size < 8:
        assert isinstance(result, BadInputError)
        return
    assert isinstance(result, RunData) and not result.complete
    if len(result.frames):
        want = frames(N_FRAMES, seed=12)
        assert_frames_equal(result.frames, want.take(slice(0, len(result.frames))))  # a prefix, whole frames


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)), min_size=1, max_size=3))
def test_bit_flipped_mcap_never_raises_anything_else(flips: list[tuple[float, int]]) -> None:
    data = bytearray(_original(".mcap"))
    for where, bit in flips:
        data[int(where * len(data))] ^= 1 << bit
    _check_salvage(_read_bytes(bytes(data), ".mcap"), ".mcap")


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cut=st.none() | st.floats(0.0, 1.0, exclude_max=True), flips=st.lists(
    st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)), max_size=2))
def test_damaged_mf4_gives_bad_input_or_data_never_another_exception(cut: float | None,
                                                                      flips: list[tuple[float, int]]) -> None:
    data = bytearray(_original(".mf4"))
    for where, bit in flips:
        data[int(where * len(data))] ^= 1 << bit
    end = len(data) if cut is None else int(cut * len(data))
    _check_salvage(_read_bytes(bytes(data[:end]), ".mf4"), ".mf4")


@pytest.mark.parametrize("suffix", [".mcap", ".mf4"])
def test_empty_file(tmp_path: Path, suffix: str) -> None:
    (tmp_path / f"e{suffix}").write_bytes(b"")
    with pytest.raises(BadInputError, match="is empty"):
        read_run(tmp_path / f"e{suffix}")


@pytest.mark.parametrize("suffix,content", [(".mcap", b"timestamp,id\n1,2\n"), (".mf4", b"timestamp,id\n1,2\n"),
                                            (".mf4", None), (".mcap", b"MDF     4.10    " + bytes(200))])
def test_wrong_file_type(tmp_path: Path, suffix: str, content: bytes | None) -> None:
    path = tmp_path / f"w{suffix}"
    path.write_bytes(_original(".mcap") if content is None else content)  # None: an MCAP named .mf4
    with pytest.raises(BadInputError, match="not a readable MDF file|not an MCAP file"):
        read_run(path)


def test_unknown_suffix_missing_file_and_directory(tmp_path: Path) -> None:
    (tmp_path / "run.dat").write_bytes(b"LOGG")
    with pytest.raises(BadInputError, match="unknown run-file type '.dat'"):
        read_run(tmp_path / "run.dat")
    (tmp_path / "00000005-643E503A.MFC").write_bytes(b"MDF     4.11    ")  # a CANedge's compressed log
    with pytest.raises(BadInputError, match="a CANedge log file compressed by the logger; convert it to a plain .MF4"):
        read_run(tmp_path / "00000005-643E503A.MFC")
    (tmp_path / "run.blf").write_bytes(b"LOGG")  # a BLF log's suffix, four bytes of its magic and nothing else
    with pytest.raises(BadInputError, match="not a readable BLF log"):
        read_run(tmp_path / "run.blf")
    with pytest.raises(BadInputError, match="no such file"):
        read_run(tmp_path / "missing.mcap")
    (tmp_path / "dir.mcap").mkdir()  # a folder is read as a recording split over files: this one holds none
    with pytest.raises(BadInputError, match="is a folder without a run file in it"):
        read_run(tmp_path / "dir.mcap")


def test_cli_reports_bad_input_in_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not mcap at all")
    result = subprocess.run([sys.executable, "-m", "daq.cli", "recover", str(bad)], capture_output=True,
                            text=True, timeout=60, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert result.returncode == 3
    assert result.stderr.strip() == f"daq: error: {bad} is not an MCAP file"
    assert bad.read_bytes() == b"not mcap at all"


def test_recover_out_writes_elsewhere_and_keeps_the_source(tmp_path: Path) -> None:
    original = _original(".mcap")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(original[: len(original) * 2 // 3])
    partial = read_run(cut)
    result = recover_run(cut, tmp_path / "fixed.mcap")
    assert result.frames == len(partial.frames) > 0 and not result.already_closed
    assert cut.read_bytes() == original[: len(original) * 2 // 3]
    fixed = read_run(tmp_path / "fixed.mcap")
    assert fixed.complete
    assert_frames_equal(fixed.frames, partial.frames)
    assert_signals_equal(fixed.signals, partial.signals)
    assert fixed.attachments == partial.attachments and fixed.metadata == partial.metadata
    with pytest.raises(BadInputError, match="same format"):
        recover_run(cut, tmp_path / "fixed.mf4")
