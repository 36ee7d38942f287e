"""A recording split over files, read as one run: a logger's session folder.

A CANedge writes one MF4 per split (every few minutes or megabytes) and starts a new session folder at each
power-up, so an FTP-75 comes off its SD card as ``LOG/<device>/<session>/00000001-63BEF5CD.MF4, ...``, the
hot phase often in the next session; CANoe and PCAN-View rotate their logs by size the same way. Given a
folder, every run file under it is read by its own format's reader and the files are joined in the order of
their first time stamp, whatever their names. Written here, not with asammdf's ``MDF.concatenate``: that
joins MDF files of one channel layout only, while a folder may hold any format ``read_run`` takes, and
each reader's frames are columns already.

Files that cover the same time (two loggers' files, the same recording twice, a log beside its own
conversion) cannot be one recording: refused, naming both. A small overlap (less than a second: receive
jitter between buses) is left to the loader, which sorts it and says so.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from coldphase.errors import BadInputError
from coldphase.records import FrameBatch, SignalBatch
from coldphase.runfile.base import RunData, concat_xcp
from coldphase.runfile.meta import time_scale
from coldphase.testsheet import JOURNAL_SUFFIX, sidecar_path

OVERLAP_LIMIT_S = 1.0  # files overlapping by more than this hold the same time twice (the loader's own limit)
GAP_NOTE_S = 10.0  # a pause between files longer than this is named (a soak, a logger restarted)
PAUSE_LIMIT_S = 6 * 3600.0  # longer than a hot soak, shorter than the 12-36 h soak before a cold start
TEST_SHEET = ".test.toml"
DATED_NS = 631_152_000 * 10**9  # 1990-01-01: stamps before it may count from the file's own start (no date)


def run_files(folder: Path, suffixes: tuple[str, ...]) -> list[Path]:
    """Every run file under ``folder`` (its subfolders too: a device folder holds one folder a session), by
    name; hidden files are left out, and an MF4 writer's journal beside its closed file. A journal without it
    is an unclosed recording: refused, naming ``daq recover``, rather than left out as a hole in the run."""
    found = []
    for path in sorted(folder.rglob("*")):
        name = path.name.lower()
        if not path.is_file() or name.startswith(".") or not name.endswith(suffixes):
            continue
        if name.endswith(JOURNAL_SUFFIX):
            closed = path.with_name(path.name[: -len(JOURNAL_SUFFIX)])
            if not closed.is_file():
                raise BadInputError(f"{folder}: {_relative(path, folder)} is the journal of a recording that was not "
                                    f"closed: `daq recover {path}` first, then read the folder")
            continue
        found.append(path)
    return found


def sheet_of_folder(folder: Path) -> Path | None:
    """The folder's test sheet: ``FOLDER.test.toml`` beside it, as beside a run file, else the one inside."""
    beside = sidecar_path(folder)
    if beside.is_file():
        return beside
    inside = sorted(p for p in folder.glob("*" + TEST_SHEET) if p.is_file())
    if len(inside) > 1:
        raise BadInputError(f"{folder} holds {len(inside)} test sheets ({', '.join(p.name for p in inside)}): keep "
                            f"one, or put {beside.name} beside the folder")
    return inside[0] if inside else None


def read_folder(folder: Path, suffixes: tuple[str, ...], read_file: Callable[[Path], RunData],
                progress: Callable[[str, float], None] | None = None) -> RunData:
    """The files under ``folder`` as one run, in time order; each file's notes name the file; ``progress``
    hears of each file before it is read (an hour of splits takes a while)."""
    paths = run_files(folder, suffixes)
    if not paths:
        raise BadInputError(f"{folder} is a folder without a run file in it ({', '.join(suffixes)})")
    parts = []
    empty = []
    for k, path in enumerate(paths):
        if progress is not None:
            progress(f"reading {_relative(path, folder)}", k / len(paths))
        run = read_file(path)
        span = _span_ns(run)
        if span is None:
            empty.append(path.name)
        else:
            parts.append((span, path, run))
    if not parts:
        raise BadInputError(f"{folder}: none of its {len(paths)} run files holds a CAN frame or an ECU sample")
    parts.sort(key=lambda part: part[0])
    notes = _joined_notes(folder, parts, empty)
    runs = [run for _, _, run in parts]
    return RunData(
        frames=FrameBatch.concat([run.frames for run in runs]),
        signals=_joined_signals(runs),
        events=[event for run in runs for event in run.events],
        quality=_joined_quality(parts),
        metadata=_joined_metadata(parts, notes),
        attachments=_joined_attachments(parts, notes),
        xcp=concat_xcp([run.xcp for run in runs]),
        complete=all(run.complete for run in runs),
        notes=notes + [f"{path.name}: {note}" for _, path, run in parts for note in run.notes],
    )


def _span_ns(run: RunData) -> tuple[int, int] | None:
    """First and last time stamp of what the file holds (frames and samples), or None for nothing."""
    stamps = [run.frames.timestamp_ns, *(batch.timestamp_ns for batch in run.signals.values())]
    stamps = [s for s in stamps if len(s)]
    if not stamps:
        return None
    return min(int(s.min()) for s in stamps), max(int(s.max()) for s in stamps)


def _joined_notes(folder: Path, parts: list[tuple[tuple[int, int], Path, RunData]], empty: list[str]) -> list[str]:
    """Refuses files that hold the same time, no date, days apart or at other time scales; says what was
    joined, and where it paused."""
    scales = {_relative(path, folder): time_scale(run.metadata.get("recorder") or {}, path) for _, path, run in parts}
    if len(set(scales.values())) > 1:
        raise BadInputError(f"{folder}: its files were recorded at other time scales ("
                            + ", ".join(f"{name} {scale:g}" for name, scale in scales.items()) + "): not one recording")
    pauses = []
    latest = parts[0]  # the file ending last of those before: one that ends later than its successor counts on
    for part in parts[1:]:
        (before, path_before, _), (after, path_after, _) = latest, part
        if part[0][1] > latest[0][1]:
            latest = part
        overlap_s = (before[1] - after[0]) / 1e9
        if overlap_s > 0 and after[0] < DATED_NS:  # both from near 0: each counts from its own start
            raise BadInputError(f"{folder}: {_relative(path_after, folder)} counts its time stamps from its own "
                                "start (the file gives no date), so split files cannot be put in time order: give "
                                "such a file on its own")
        if overlap_s > OVERLAP_LIMIT_S:
            raise BadInputError(f"{folder}: {_relative(path_after, folder)} and {_relative(path_before, folder)} "
                                f"cover the same {overlap_s:.1f} s (another logger's files, or one recording "
                                "twice): give a folder of one recording's files")
        if -overlap_s > PAUSE_LIMIT_S:
            raise BadInputError(f"{folder}: {_duration(-overlap_s)} pass between {_relative(path_before, folder)} "
                                f"and {_relative(path_after, folder)}: longer than a test's soak before its hot "
                                "repeat, so they are two tests (a preconditioning drive, another day's): give the "
                                "folder of one test's files")
        if -overlap_s > GAP_NOTE_S:
            pauses.append(f"{_duration(-overlap_s)} before {_relative(path_after, folder)}")
    names = [_relative(path, folder) for _, path, _ in parts]
    joined = names[0] if len(names) == 1 else f"{names[0]} ... {names[-1]}"
    notes = [f"{folder}: {len(parts)} file(s) joined in time order ({joined})"
             + (f"; pauses: {', '.join(pauses)}" if pauses else "")]
    if empty:
        notes.append(f"{folder}: {len(empty)} file(s) with no frame and no sample left out ({', '.join(empty)})")
    return notes


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.0f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


def _relative(path: Path, folder: Path) -> str:
    return str(path.relative_to(folder))


def _joined_signals(runs: list[RunData]) -> dict[str, SignalBatch]:
    """Each raster's samples file after file; a variable some files lack is NaN there (another --measure)."""
    rasters: dict[str, list[SignalBatch]] = {}
    for run in runs:
        for raster, batch in run.signals.items():
            rasters.setdefault(raster, []).append(batch)
    return {raster: SignalBatch.concat(_widened(batches)) for raster, batches in rasters.items()}


def _widened(batches: list[SignalBatch]) -> list[SignalBatch]:
    """The batches over the union of their variables, in order of first appearance."""
    names: list[str] = []
    units: dict[str, str] = {}
    for batch in batches:
        for k, name in enumerate(batch.names):
            if name not in units:
                names.append(name)
                units[name] = batch.units[k] if k < len(batch.units) else ""
    if all(batch.names == names for batch in batches):
        return batches
    widened = []  # an integer column cannot hold a gap: the float one does, so the joined raster has none
    for batch in batches:
        values = np.full((len(batch), len(names)), np.nan)
        for k, name in enumerate(batch.names):
            values[:, names.index(name)] = batch.values[:, k]
        widened.append(SignalBatch(batch.raster, names, batch.timestamp_ns, values, [units[n] for n in names], {},
                                   dict(batch.texts)))
    return widened


def _joined_quality(parts: list[tuple[tuple[int, int], Path, RunData]]) -> dict:
    """A recorder's quality record counts one file: with several, each under its file's name."""
    records = {path.name: run.quality for _, path, run in parts if run.quality}
    if len(records) <= 1:
        return next(iter(records.values()), {})
    return {"files": records}


def _joined_metadata(parts: list[tuple[tuple[int, int], Path, RunData]], notes: list[str]) -> dict:
    """The first file's recorder and test sheet; a later file's other test sheet is named."""
    metadata = dict(parts[0][2].metadata)
    for _, path, run in parts:
        text = run.metadata.get("test_toml")
        if text is None:
            continue
        if metadata.get("test_toml") is None:
            metadata["test_toml"], metadata["test"] = text, run.metadata.get("test") or {}
        elif text != metadata["test_toml"]:
            notes.append(f"{path.name} embeds another test sheet than the first file's: the first one is used")
    return metadata


def _joined_attachments(parts: list[tuple[tuple[int, int], Path, RunData]], notes: list[str]) -> dict[str, bytes]:
    """Every file's attachments (its DBC, its A2L); one named alike in two files with other content keeps
    the first file's, and says so."""
    attachments: dict[str, bytes] = {}
    for _, path, run in parts:
        for name, content in run.attachments.items():
            if name not in attachments:
                attachments[name] = content
            elif attachments[name] != content:
                notes.append(f"{path.name} attaches another {name} than an earlier file: the earlier one is used")
    return attachments
