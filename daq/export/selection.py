"""What part of a run an export takes: which signals, which time window, which raster.

Bad options are the user's to fix and come back as one line: a malformed raster, a window
that ends before it starts or an unknown format are exit 2 (bad command-line options); a
signal the run does not hold, or a window the run does not reach, exit 5 (the data cannot
answer).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from coldphase.errors import EXIT_USAGE, DataError, UserError
from daq.export.coverage import nothing_decoded
from daq.export.blocks import Block, RunInfo

RASTER_UNITS_S = {"us": 1e-6, "ms": 1e-3, "s": 1.0, "min": 60.0}
_RASTER = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(us|ms|s|min)?\s*$")
MAX_WINDOW_S = 1e9  # --start/--end: 31 years, far past any run and within int64 nanoseconds (292 years)


def usage_error(message: str) -> UserError:
    return UserError(message, exit_code=EXIT_USAGE)


def parse_raster(text: str | None) -> float | None:
    """``100ms``, ``0.5s``, ``1`` (seconds) -> seconds; None keeps the samples as recorded."""
    if text is None:
        return None
    match = _RASTER.match(text)
    if not match or float(match.group(1)) <= 0:
        raise usage_error(f"--raster {text!r}: give a positive time such as 10ms, 100ms or 1s")
    return float(match.group(1)) * RASTER_UNITS_S[match.group(2) or "s"]


def parse_signals(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise usage_error("--signals: give signal names separated by commas, e.g. EMS_EngSpeed,IgnAngleAct")
    return names


@dataclass(frozen=True)
class Selection:
    """Signals (None: all) and the window in seconds from the run's start (None: open)."""

    signals: list[str] | None
    start_s: float | None
    end_s: float | None

    def __post_init__(self) -> None:
        for name, value in (("--start", self.start_s), ("--end", self.end_s)):
            if value is not None and not abs(value) <= MAX_WINDOW_S:  # NaN, inf, or past int64 nanoseconds
                raise usage_error(f"{name} {value}: give seconds from the start of the run (at most {MAX_WINDOW_S:g})")
        if self.start_s is not None and self.end_s is not None and self.start_s >= self.end_s:
            raise usage_error(f"--start {self.start_s:g} s is not before --end {self.end_s:g} s")

    def wanted(self, info: RunInfo) -> set[str] | None:
        """The selected names, each checked against what the run holds."""
        if self.signals is None:
            return None
        known = {name for source in info.sources.values() for name in source.names}
        nothing = nothing_to_export(info) if not known else None
        if nothing is not None:
            raise nothing
        for name in self.signals:
            if name not in known:
                _in_database(info, name)
                close = sorted(k for k in known if name.lower() in k.lower() or k.lower() in name.lower())
                hint = f"; did you mean {', '.join(close[:3])}?" if close else f"; it has {len(known)} signals, e.g. " \
                    + ", ".join(sorted(known)[:4])
                raise DataError(f"--signals: the run has no signal {name!r}{hint}")
        return set(self.signals)

    def window_ns(self, info: RunInfo) -> tuple[int | None, int | None]:
        start = None if self.start_s is None else info.unstretch(self.start_s)
        end = None if self.end_s is None else info.unstretch(self.end_s)
        return start, end

    def blocks(self, info: RunInfo, blocks: Iterator[Block]) -> Iterator[Block]:
        """The blocks cut to the window (both ends included)."""
        start, end = self.window_ns(info)
        for block in blocks:
            if start is None and end is None:
                yield block
                continue
            keep = np.ones(block.time_ns.shape, bool)
            if start is not None:
                keep &= block.time_ns >= start
            if end is not None:
                keep &= block.time_ns <= end
            if keep.any():
                yield Block(block.kind, block.source, block.names, block.units, block.time_ns[keep],
                            block.values[keep], {n: c[keep] for n, c in block.exact.items()},
                            {n: c[keep] for n, c in block.texts.items()})


def _in_database(info: RunInfo, name: str) -> None:
    """A signal of the database whose message has no frame to decode: say that, and why, not "no signal"."""
    message = next((m for m in info.dbc.messages if any(s.name == name for s in m.signals)), None)
    if message is None:
        return
    why = next((note for note in info.coverage.notes if f" {message.name}: " in note), None)
    raise DataError(f"--signals: {name} is a signal of {message.name} (0x{message.frame_id:X}), of which the run "
                    f"has no frame to decode" + (f": {why}" if why else ""))


def nothing_to_export(info: RunInfo) -> DataError | None:
    """A run with no sample at all (its frames none of the database's messages): why, with the frames' ids."""
    if any(source.samples for source in info.sources.values()):
        return None
    return DataError(nothing_decoded(info.path, info.dbc, info.coverage))


def window_text(selection: Selection) -> str:
    """The window as given: only the bounds the user set."""
    if selection.start_s is not None and selection.end_s is not None:
        return f"between --start {selection.start_s:g} s and --end {selection.end_s:g} s"
    if selection.start_s is not None:
        return f"after --start {selection.start_s:g} s"
    return f"before --end {selection.end_s:g} s"


def check_window_reached(info: RunInfo, selection: Selection, written: int) -> None:
    """Nothing exported: the run has nothing to decode, or the window misses it; say which, not an empty file."""
    if written:
        return
    nothing = nothing_to_export(info)
    if nothing is not None:
        raise nothing
    if selection.start_s is None and selection.end_s is None:
        raise DataError(f"{info.path}: no sample of the selected signals to export")
    raise DataError(f"{info.path}: no samples {window_text(selection)} (seconds from the run's start)")
