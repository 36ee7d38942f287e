"""Every signal on one 10 Hz time base: the rows the phases and models work on.

Each row stands for one 100 ms bin. Signals faster than the bin (10-20 ms) are
averaged over it, so a fuel flow integrates exactly and a fuel cut-off flag becomes
the fraction of the bin the fuel was off; slower ones (100 ms) are interpolated to
the bin centre; states (gear, TCC) hold their last value. Silences longer than
``GAP_S`` (key-off) stay empty (NaN) rather than being bridged.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc import names
from postproc.pipeline.types import GAP_S, Series

DT_S = 0.1
PERIOD_SAMPLES = 10_000  # enough to know a signal's period; a long log need not be sorted for it
FAST_FRACTION = 0.75  # a signal with at least ~1.3 samples per bin is averaged, a slower one interpolated


def _bridgeable(t: np.ndarray, at: np.ndarray, edge_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Index of the sample after each ``at`` and whether a value can be given there: the samples
    around it are close enough to bridge, or it lies within ``edge_s`` (a sample period) of the
    first or last sample."""
    after = np.searchsorted(t, at, side="right")
    inside = (after > 0) & (after < t.size)
    before_t = t[np.clip(after - 1, 0, t.size - 1)]
    after_t = t[np.clip(after, 0, t.size - 1)]
    near_edge = ((after == 0) & (t[0] - at <= edge_s)) | ((after == t.size) & (at - t[-1] <= edge_s))
    return after, (inside & (after_t - before_t <= GAP_S)) | near_edge


def _interpolate(t: np.ndarray, v: np.ndarray, at: np.ndarray, edge_s: float) -> np.ndarray:
    _, ok = _bridgeable(t, at, edge_s)
    return np.where(ok, np.interp(at, t, v), np.nan)


def _hold(t: np.ndarray, v: np.ndarray, at: np.ndarray, edge_s: float) -> np.ndarray:
    after, ok = _bridgeable(t, at, edge_s)
    return np.where(ok, v[np.clip(after - 1, 0, v.size - 1)], np.nan)


def _bin_mean(t: np.ndarray, v: np.ndarray, n_rows: int, dt_s: float, edge_s: float) -> np.ndarray:
    rows = np.floor(t / dt_s).astype(np.int64)
    keep = (rows >= 0) & (rows < n_rows)
    counts = np.bincount(rows[keep], minlength=n_rows)
    sums = np.bincount(rows[keep], weights=v[keep], minlength=n_rows)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = sums / counts
    filled = counts > 0
    if filled.all() or not filled.any():
        return mean
    centres = (np.arange(n_rows) + 0.5) * dt_s
    holes = ~filled  # a bin the jitter left empty: bridge from its neighbours, unless it is a real gap
    mean[holes] = _interpolate(centres[filled], mean[filled], centres[holes], edge_s)
    return mean


def resample(series: Series, n_rows: int, dt_s: float = DT_S) -> np.ndarray:
    """One signal on the bins [k dt, (k+1) dt), k < n_rows."""
    ok = np.isfinite(series.values)
    t, v = series.time_s[ok], series.values[ok]
    if t.size == 0:
        return np.full(n_rows, np.nan)
    centres = (np.arange(n_rows) + 0.5) * dt_s
    period_s = float(np.median(np.diff(t[:PERIOD_SAMPLES]))) if t.size > 1 else dt_s
    if series.kind == "state":
        return _hold(t, v, centres, period_s)
    if period_s < FAST_FRACTION * dt_s:  # several samples per bin: average them
        return _bin_mean(t, v, n_rows, dt_s, dt_s)
    if series.kind == "boolean":
        return _hold(t, v, centres, period_s)
    return _interpolate(t, v, centres, period_s)


def _window(series: Series, start_s: float, end_s: float) -> Series:
    """The samples that can matter for bins in [start_s, end_s), on time from ``start_s``."""
    low = np.searchsorted(series.time_s, start_s - GAP_S - 1.0)
    high = np.searchsorted(series.time_s, end_s + GAP_S + 1.0)
    return Series(series.time_s[low:high] - start_s, series.values[low:high], series.unit, series.source,
                  series.kind)


def align(series: dict[str, Series], dt_s: float = DT_S, start_s: float = 0.0, n_rows: int | None = None,
          progress=None, columns: tuple[str, ...] | None = None) -> pd.DataFrame:
    """Signals as one table, a row per bin [start_s + k dt, start_s + (k+1) dt); ``time_s`` is each
    bin's start. Without ``n_rows``, the bins run to the last sample of the run; ``columns`` picks
    the signals (all by default)."""
    if n_rows is None:
        end_s = max((float(s.time_s[-1]) for s in series.values() if s.time_s.size), default=0.0)
        n_rows = int(np.floor((end_s - start_s) / dt_s)) + 1
    end_s = start_s + n_rows * dt_s
    chosen = sorted(name for name in series if columns is None or name in columns)
    table_columns = {"time_s": start_s + np.arange(n_rows) * dt_s}
    for k, name in enumerate(chosen):
        table_columns[name] = resample(_window(series[name], start_s, end_s), n_rows, dt_s)
        if progress is not None:
            progress((k + 1) / len(chosen))
    table = pd.DataFrame(table_columns)
    if names.SPARK_MBT in table and names.SPARK_ACT in table:
        table[names.SPARK_RETARD] = table[names.SPARK_MBT] - table[names.SPARK_ACT]
    table.attrs["units"] = {name: s.unit for name, s in series.items()} | {
        "time_s": "s", names.SPARK_RETARD: "deg"}
    return table
