"""An MF4 run re-saved, converted or cut in asammdf (its GUI or a script, as a lab does before sending a run
on) reads as what it holds, with a note that says it was changed, not that it is damaged.

Before: asammdf's conversion to MDF 4.20 moves the header's start time by a fraction of a microsecond and a cut
keeps a part of each group, so the recorder's checksums failed and the run was called damaged and not closed
cleanly ("the stored data fails its CRC (file damaged): values may be wrong")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.helpers.runfile_synth import assert_frames_equal, assert_signals_equal, frames, signals, write_all

from coldphase.runfile import open_writer, read_run
from coldphase.runfile.mf4_format import edits_in_history

DBC = Path(__file__).resolve().parents[2] / "dbc" / "vehicle.dbc"


@pytest.fixture(scope="module")
def own(tmp_path_factory) -> tuple[Path, tuple]:
    batch, sigs = frames(20_000, seed=4), signals(2_000, seed=4)
    path = tmp_path_factory.mktemp("own") / "run.mf4"
    with open_writer(path, dbc=DBC, test_toml='[test]\ncycle = "FTP-75"\n', recorder={"name": "coldphase daq"}) as w:
        write_all(w, batch, sigs, step=1_999)
    return path, (batch, sigs)


def _mdf(path: Path):
    from asammdf import MDF

    return MDF(path)


def test_the_recorders_own_file_has_no_edit_in_its_history(own):
    path, _ = own
    assert edits_in_history(_mdf(path)) == []  # else a real damage of our own file would be called an edit
    assert read_run(path).notes == []


def test_a_run_resaved_compressed_reads_the_same_without_a_note(own, tmp_path):
    path, (batch, sigs) = own
    _mdf(path).save(tmp_path / "resaved.mf4", compression=2)
    run = read_run(tmp_path / "resaved.mf4")
    assert run.complete and run.notes == []
    assert_frames_equal(run.frames, batch)
    assert_signals_equal(run.signals, sigs)


def test_a_run_converted_to_mdf_420_is_read_whole_and_said_changed(own, tmp_path):
    path, (batch, sigs) = own
    _mdf(path).convert("4.20").save(tmp_path / "v420.mf4")
    run = read_run(tmp_path / "v420.mf4")
    assert run.complete
    assert len(run.notes) == 1 and run.notes[0].startswith("changed after recording (Converted from ")
    assert "damaged" not in run.notes[0]
    shift = run.frames.timestamp_ns - batch.timestamp_ns  # the header's start time, through a float
    assert np.all(shift == shift[0]) and abs(int(shift[0])) < 1_000
    np.testing.assert_array_equal(run.frames.data, batch.data)
    assert {k: len(b) for k, b in run.signals.items()} == {k: len(b) for k, b in sigs.items()}


def test_a_cut_run_holds_its_part_and_is_said_cut_not_damaged(own, tmp_path):
    path, (batch, _) = own
    _mdf(path).cut(start=0.5, stop=1.0).save(tmp_path / "cut.mf4")  # seconds from the file's start
    run = read_run(tmp_path / "cut.mf4")
    assert run.complete and 0 < len(run.frames) < len(batch)
    assert run.notes[0].startswith("changed after recording (Cut from 0.5s to 1.0s (asammdf ")
