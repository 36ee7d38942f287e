"""Two recorders' clocks put on one: offset and drift from the cross-correlation of a signal both carry.

A lab's CAN log (CANalyzer, PCAN-View, candump) and the ECU's variables (INCA, CANape) come in
two files started by hand seconds apart, each stamped by its own PC's clock, which also runs a
few tens of ppm fast or slow. Both carry engine speed, whose transients are sharp: one
cross-correlation over the whole run finds the coarse lag, and lags found window by window
along the run give the drift as the slope of a straight line through them.

    ecu_time = offset + (1 + drift) * log_time     (seconds from the log's first sample)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from coldphase.errors import DataError
from postproc.pipeline.types import GAP_S, ClockFit

STEP_S = 0.01  # the common grid: the CAN engine speed's 10 ms period, the ECU's fastest raster
WINDOWS = 8  # lags measured along the run, for the drift
MIN_WINDOW_S = 60.0
SEARCH_S = 2.0  # each window's lag is searched this far around the coarse lag (2 s is 1000 ppm over 2000 s)
MIN_CORRELATION = 0.8  # below it the two signals are not the same run's
MIN_SWING = 0.1  # a window whose signal swings less than this share of the run's (idle, key-off) has no lag to find
OUTLIER_S = 0.05  # a window's lag this far off the line through the others is a false match, dropped


def _grid(time_s: np.ndarray, values: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The signal on a uniform STEP_S grid from its first finite sample, mean removed, and where the
    grid is within GAP_S of a sample (a key-off's silence is bridged by a straight line that would
    match any lag: no window is measured on it)."""
    ok = np.isfinite(values) & np.isfinite(time_s)
    t, v = time_s[ok], values[ok]
    if t.size < 2 or t[-1] - t[0] < 10 * STEP_S:
        raise DataError("too few samples to align the clocks on")
    at = t[0] + np.arange(int((t[-1] - t[0]) / STEP_S) + 1) * STEP_S
    gridded = np.interp(at, t, v)
    after = np.clip(np.searchsorted(t, at), 1, t.size - 1)
    measured = (t[after] - t[after - 1]) <= GAP_S
    return float(t[0]), gridded - gridded.mean(), measured


def _peak(c: np.ndarray) -> float:
    """Sub-sample position of the maximum of ``c`` (parabola through the peak and its neighbours)."""
    k = int(np.argmax(c))
    if 0 < k < c.size - 1:
        denominator = c[k - 1] - 2.0 * c[k] + c[k + 1]
        if denominator < 0:
            return k + 0.5 * (c[k - 1] - c[k + 1]) / denominator
    return float(k)


def _window_lag(ref: np.ndarray, ref_t0: float, seg: np.ndarray, seg_t0: float,
                lag_s: float) -> tuple[float, float] | None:
    """(lag, correlation) of one window ``seg`` of the ECU signal against the log's, near ``lag_s``."""
    margin = int(SEARCH_S / STEP_S)
    start = int(round((seg_t0 - lag_s - ref_t0) / STEP_S)) - margin
    lo, hi = max(start, 0), min(start + seg.size + 2 * margin, ref.size)
    part = ref[lo:hi]
    if part.size <= seg.size or np.std(seg) == 0:
        return None
    r = _pearson_by_lag(part, seg)
    k = _peak(r)
    return seg_t0 - (ref_t0 + (lo + k) * STEP_S), float(r[int(round(k))])


def _pearson_by_lag(part: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Pearson correlation of ``seg`` with each stretch of ``part`` of its length: unlike the raw
    cross-correlation, not drawn to where ``part`` happens to swing widest."""
    from scipy import signal as sps  # here: only a second file's clock needs it, and it costs 0.5 s to import

    m = seg.size
    centred = seg - seg.mean()
    dots = sps.correlate(part, centred, mode="valid", method="fft")
    sums = np.concatenate(([0.0], np.cumsum(part)))
    squares = np.concatenate(([0.0], np.cumsum(part * part)))
    s1 = sums[m:] - sums[:-m]
    spread = np.maximum(squares[m:] - squares[:-m] - s1 * s1 / m, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = dots / np.sqrt(spread * float(centred @ centred))
    return np.nan_to_num(r, nan=-1.0)


def _lags(ref: tuple[float, np.ndarray, np.ndarray], ecu: tuple[float, np.ndarray, np.ndarray],
          coarse_s: float) -> tuple[list[tuple[float, float]], float]:
    """(ECU time, lag) of each window where the ECU signal moves, and the best correlation any reached."""
    (ref_t0, ref_v, _), (ecu_t0, ecu_v, measured) = ref, ecu
    count = int(min(WINDOWS, max(1, ecu_v.size * STEP_S // MIN_WINDOW_S)))
    size = ecu_v.size // count
    swing = np.std(ecu_v[measured]) if measured.any() else 0.0
    points, best = [], 0.0
    for w in range(count):
        part = slice(w * size, (w + 1) * size)
        if measured[part].mean() < 0.9 or np.std(ecu_v[part]) < MIN_SWING * swing:
            continue
        found = _window_lag(ref_v, ref_t0, ecu_v[part], ecu_t0 + w * size * STEP_S, coarse_s)
        if found is not None:
            best = max(best, found[1])
            if found[1] >= MIN_CORRELATION:
                points.append((ecu_t0 + (w + 0.5) * size * STEP_S, found[0]))
    return points, best


def _line(points: list[tuple[float, float]]) -> tuple[float, float, float, int]:
    """ecu = offset + slope * log through the windows, once more without the windows far off it:
    (offset, slope, scatter in s rms, windows kept)."""
    ecu_t = np.array([t for t, _ in points])
    log_t = ecu_t - np.array([lag for _, lag in points])
    keep = np.ones(ecu_t.size, bool)
    for _ in range(2):
        if keep.sum() > 1:
            slope, offset = np.polyfit(log_t[keep], ecu_t[keep], 1)
        else:
            slope, offset = 1.0, float(np.mean(ecu_t[keep] - log_t[keep]))
        residual = ecu_t - (offset + slope * log_t)
        keep = np.abs(residual) <= max(OUTLIER_S, 3.0 * float(np.median(np.abs(residual))))
    return float(offset), float(slope), float(np.sqrt(np.mean(residual[keep] ** 2))), int(keep.sum())


def fit_clock(name: str, log_t: np.ndarray, log_v: np.ndarray, ecu_t: np.ndarray, ecu_v: np.ndarray) -> ClockFit:
    """The ECU file's clock against the log's from one signal both hold (times in seconds, each on its own clock)."""
    from scipy import signal as sps  # as in _pearson_by_lag

    ref, ecu = _grid(log_t, log_v), _grid(ecu_t, ecu_v)
    whole = sps.correlate(ecu[1], ref[1], mode="full", method="fft")
    lags = sps.correlation_lags(ecu[1].size, ref[1].size, mode="full")
    coarse_s = ecu[0] - ref[0] + lags[int(np.argmax(whole))] * STEP_S  # ecu time - log time
    points, best = _lags(ref, ecu, coarse_s)
    if not points:
        raise DataError(f"its {name} does not match the log's anywhere (best correlation {best:.2f}): "
                        "the two files are not of the same run")
    offset, slope, scatter_s, kept = _line(points)
    fit = ClockFit(name, offset, (slope - 1.0) * 1e6, 0.0, scatter_s * 1e3, kept)
    return replace(fit, correlation=_aligned_correlation(fit, ref, ecu))


def _aligned_correlation(fit: ClockFit, ref: tuple[float, np.ndarray, np.ndarray],
                         ecu: tuple[float, np.ndarray, np.ndarray]) -> float:
    """Pearson correlation of the two signals where both were measured, the ECU's on the log's clock."""
    (ref_t0, ref_v, ref_ok), (ecu_t0, ecu_v, ecu_ok) = ref, ecu
    mapped = fit.to_log_time(ecu_t0 + np.arange(ecu_v.size) * STEP_S)
    index = np.rint((mapped - ref_t0) / STEP_S).astype(np.int64)
    inside = (index >= 0) & (index < ref_v.size) & ecu_ok
    inside[inside] &= ref_ok[index[inside]]
    if inside.sum() < 3:
        return 0.0
    on_log = np.interp(mapped[inside], ref_t0 + np.arange(ref_v.size) * STEP_S, ref_v)
    return float(np.corrcoef(on_log, ecu_v[inside])[0, 1]) if np.std(on_log) > 0 else 0.0
