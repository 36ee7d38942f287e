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
from daq.export.run_stream import Block, RunInfo

RASTER_UNITS_S = {"us": 1e-6, "ms": 1e-3, "s": 1.0, "min": 60.0}
_RASTER = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(us|ms|s|min)?\s*$")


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
            if value is not None and not np.isfinite(value):
                raise usage_error(f"{name} {value}: give seconds from the start of the run")
        if self.start_s is not None and self.end_s is not None and self.start_s >= self.end_s:
            raise usage_error(f"--start {self.start_s:g} s is not before --end {self.end_s:g} s")

    def wanted(self, info: RunInfo) -> set[str] | None:
        """The selected names, each checked against what the run holds."""
        if self.signals is None:
            return None
        known = {name for source in info.sources.values() for name in source.names}
        for name in self.signals:
            if name not in known:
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
                            block.values[keep], {n: c[keep] for n, c in block.exact.items()})


def check_window_reached(info: RunInfo, selection: Selection, written: int) -> None:
    """A window the run does not reach exported nothing: say so rather than leave an empty file."""
    if written == 0:
        raise DataError(f"{info.path}: no samples between --start {selection.start_s} and --end {selection.end_s} "
                        "(seconds from the run's start)")
