"""One recording made ready for analysis: loaded, decoded, and on the whole-run 10 Hz table.

Shared by the report pipeline and the friction fit, so both see a file the same way.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from coldphase.dbcs import DbcOption

from coldphase.errors import DataError

import numpy as np
import pandas as pd

from postproc import names
from postproc.pipeline import channels
from postproc.pipeline.align import DT_S, align
from postproc.pipeline.decode import decode, frames_sentence
from postproc.pipeline.ecu_file import with_ecu
from postproc.pipeline.load import load_run
from postproc.pipeline.phases import engine_starts_s
from postproc.pipeline.reading import Reading
from postproc.pipeline.types import ClockFit, Decoded, LoadedRun, Prepared, Progress, Share, silent


def window(prepared: Prepared, start_s: float, rows: int) -> pd.DataFrame:
    """All signals on bins of DT_S from ``start_s`` (a phase on its own time base)."""
    return align(prepared.decoded.series, DT_S, start_s, rows)


def engine_starts(prepared: Prepared) -> np.ndarray:
    """The file's engine starts, s (none without an engine-running signal)."""
    running = prepared.decoded.series.get(names.ENGINE_RUNNING)
    return engine_starts_s(running) if running is not None else np.empty(0)


def prepare(path: Path, report: Progress = silent, share: tuple[float, float] = (0.0, 1.0),
            columns: tuple[str, ...] | None = None, ecu: Path | None = None,
            reading: Reading = Reading()) -> Prepared:
    """Read, decode and align ``path`` in one call (the fits' way; the analysis runs the three steps
    itself); ``share`` is this step's part of the overall progress."""
    part = Share(report, *share)
    loaded = read(path, part, reading.dbc)
    decoded, clock = decoded_run(loaded, part, ecu, reading)
    return aligned(loaded, decoded, clock, part, columns)


READ_SHARE = 0.3  # of a file's progress, before its decoding starts (decoded_run)


def read(path: Path, part: Share, dbc: tuple[DbcOption, ...] = ()) -> LoadedRun:
    """Step 1: the file on vehicle time (pipeline/load.py), its frames decoded with ``dbc`` where given."""
    part.report(f"reading {path.name}", 0.0)
    return load_run(path, dbc, lambda what, fraction: part.report(what, READ_SHARE * fraction))


def decoded_run(loaded: LoadedRun, part: Share, ecu: Path | None = None,
                reading: Reading = Reading()) -> tuple[Decoded, ClockFit | None]:
    """Step 2: the file's signals under the contract's names (the reading's channel map applied), with the ECU's
    variables from a second file (``ecu``, pipeline/ecu_file.py) and how its clock was aligned."""
    path = loaded.path
    part.report(f"decoding {path.name}", READ_SHARE)
    decoded = decode(loaded.frames, loaded.signals, loaded.dbc, loaded.origin_ns)
    _some_frame_known(loaded, decoded)
    if ecu is not None:
        part.report(f"aligning {Path(ecu).name} on {path.name}", 0.4)
        merged = with_ecu(loaded, decoded, Path(ecu), reading)
        return merged.decoded, merged.clock
    if reading.channel_map is not None:  # the file's names -> the contract's (pipeline/channels.py)
        series, mapped = channels.apply(decoded.series, reading.channel_map, path)
        decoded = replace(decoded, series=series, notes=decoded.notes + tuple(mapped))
    return decoded, None


def aligned(loaded: LoadedRun, decoded: Decoded, clock: ClockFit | None, part: Share,
            columns: tuple[str, ...] | None = None) -> Prepared:
    """Step 3: the whole run on one 10 Hz table (only ``columns``, when given: the phases are re-aligned
    on their own time base anyway)."""
    _within_days(loaded)
    table = align(decoded.series, DT_S, columns=columns,
                  progress=lambda f: part.report(f"aligning {loaded.path.name}", 0.5 + 0.5 * f))
    return Prepared(loaded, decoded, table, clock)


SPAN_LIMIT_S = 48 * 3600.0  # a test and its hot repeat lie within hours; the 10 Hz grid below spans the run


def _within_days(loaded: LoadedRun) -> None:
    """A run spanning days holds more than one test (or a clock that jumped): its 10 Hz grid alone would take
    gigabytes, so it is refused naming where the data pause longest."""
    columns = [c for c in (loaded.frames.timestamp_ns, *(b.timestamp_ns for b in loaded.signals.values())) if c.size]
    if not columns or (max(c[-1] for c in columns) - min(c[0] for c in columns)) / 1e9 <= SPAN_LIMIT_S:
        return  # the loader sorted each column: the ends are its first and last stamps
    stamps = np.sort(np.concatenate(columns))
    pause = int(np.argmax(np.diff(stamps)))
    raise DataError(f"{loaded.path}: its data span {(stamps[-1] - stamps[0]) / 86400e9:.1f} days, the longest pause "
                    f"{(stamps[pause + 1] - stamps[pause]) / 86400e9:.1f} days from "
                    f"{(stamps[pause] - stamps[0]) / 1e9:.0f} s on: more than one test, or a clock that jumped; "
                    "give the recording of one test")


def _some_frame_known(loaded: LoadedRun, decoded: Decoded) -> None:
    """A file of CAN frames only, none of them a message of the DBC: the wrong DBC, or another car's log."""
    if not len(loaded.frames) or loaded.signals or any(m.frames for m in decoded.quality.messages):
        return
    raise DataError(f"{loaded.path}: {frames_sentence(len(loaded.frames), decoded.quality, loaded.dbc.origin)}")
