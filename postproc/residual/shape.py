"""What is left, in words: when, at which operating points, how large.

When no candidate explains the residual, forcing one would hide it; an engineer needs
its shape instead. The spans are the stretches where the residual flow, smoothed over
three 10 s bins, keeps one sign and stays above a quarter of its peak: compact enough
to point at an operating condition, the largest few by the fuel they carry.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc import names
from postproc.residual.bins import bin_grams, bin_starts
from postproc.residual.result import ResidualResult
from postproc.residual.facts import LoopFacts

MIN_SPAN_PCT = 0.3  # points of the hot bag: smaller spans are the drive's scatter
SMOOTH_BINS, PEAK_SHARE, MAX_SPANS = 3, 0.25, 3
LIGHT_LOAD_NM = 40.0
LOAD_CLASSES = ("idling", "on overrun with the fuel cut", f"at light load (< {LIGHT_LOAD_NM:g} Nm)", "at higher load")
IDLE, CAT_HEAT = "EMS_IdleActive", "CatHeatActive"


def spans(bins_pct: np.ndarray) -> list[tuple[int, int, float]]:
    """(first bin, end bin, points) of each stretch of one sign above a quarter of the smoothed peak."""
    smooth = np.convolve(bins_pct, np.ones(SMOOTH_BINS) / SMOOTH_BINS, mode="same")
    level = PEAK_SHARE * np.abs(smooth).max()
    sign = np.where(np.abs(smooth) >= level, np.sign(smooth), 0.0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0.0], sign, [0.0]])) != 0)
    found = [(int(a), int(b), float(bins_pct[a:b].sum())) for a, b in zip(edges[:-1], edges[1:]) if sign[a] != 0]
    large = sorted((f for f in found if abs(f[2]) >= MIN_SPAN_PCT), key=lambda f: -abs(f[2]))[:MAX_SPANS]
    return sorted(large)


def _flag(rows: pd.DataFrame, name: str) -> np.ndarray:
    """A recorded on/off signal, off where it is missing."""
    if name not in rows:
        return np.zeros(len(rows), dtype=bool)
    return np.nan_to_num(rows[name].to_numpy(dtype=np.float64)) > 0.5


def _load_class(cold: pd.DataFrame) -> np.ndarray:
    light = cold[names.ENGINE_TORQUE].to_numpy() < LIGHT_LOAD_NM
    return np.select([_flag(cold, IDLE), _flag(cold, names.FUEL_CUTOFF), light], [0, 1, 2], default=3)


def _span_sentence(a: LoopFacts, flow_g_s: np.ndarray, first: int, last: int) -> str:
    starts = np.append(bin_starts(flow_g_s.size, a.dt_s), flow_g_s.size)
    lo, hi = int(starts[first]), int(starts[last])
    cold = a.cold.iloc[lo:hi]
    grams = float(flow_g_s[lo:hi].sum() * a.dt_s)
    pct = grams / a.bags.hot_g * 100.0
    t0, t1 = lo * a.dt_s, hi * a.dt_s
    d = a.cold_distance_km
    classes = _load_class(cold)
    per_class = np.array([flow_g_s[lo:hi][classes == k].sum() * a.dt_s for k in range(len(LOAD_CLASSES))])
    main = int(np.argmax(per_class * np.sign(grams)))
    coolant, oil = cold[names.COOLANT], cold[names.OIL]
    cat = cold[CAT_HEAT].mean() * 100.0 if CAT_HEAT in cold else float("nan")
    return (f"{t0:.0f}-{t1:.0f} s ({d[lo]:.2f}-{d[hi - 1]:.2f} km): the measured curve "
            f"{'gains' if grams > 0 else 'loses'} {abs(pct):.2f} pt ({abs(grams):.1f} g, "
            f"{grams / (t1 - t0) * 1000:+.1f} mg/s on average) against the model; the cold car at "
            f"{cold[names.VEHICLE_SPEED].mean():.0f} km/h, {cold[names.ENGINE_SPEED].mean():.0f} rpm and "
            f"{cold[names.ENGINE_TORQUE].mean():.0f} Nm on average, idling {np.mean(classes == 0) * 100:.0f} % of the "
            f"time, coolant {coolant.min():.0f}-{coolant.max():.0f} degC, oil {oil.min():.0f}-{oil.max():.0f} degC"
            + (f", catalyst heating {cat:.0f} % of the time" if np.isfinite(cat) else "")
            + f"; {per_class[main] / grams * 100:.0f} % of it {LOAD_CLASSES[main]}.")


def moved_spans(a: LoopFacts, moved_g_s: np.ndarray) -> list[str]:
    """When and at which operating points the model's readings moved from the central one (the largest spans)."""
    bins_pct = bin_grams(moved_g_s, a.dt_s) / a.bags.hot_g * 100.0
    sentences = [_span_sentence(a, moved_g_s, first, last) for first, last, _ in spans(bins_pct)]
    return [s.replace("the measured curve", "the model's reading", 1) for s in sentences]


def describe(a: LoopFacts, result: ResidualResult) -> list[str]:
    """Sentences on the residual left after the loop: the overall figures, then its largest spans."""
    after = result.after
    added = [e.candidate.label for e in result.added]
    head = (f"After adding {', '.join(added)}, a residual is left" if added
            else "No candidate of the library explains the residual") + (
        f": {after.rms_pct:.2f} pt RMS over the phase, {after.final_pct:+.2f} pt at its end (tolerances "
        f"{result.max_rms_pct:g} and {result.max_final_pct:g} pt)") + (
        f", and the model's readings took {result.absorbed_pct:+.2f} pt ({result.absorbed_move:.2f} x the 95 % "
        f"half-width Table 1's rows leave them, bar {result.max_move:g})."
        if result.outside_library else ".")
    flow = result.after_g_s
    bins_pct = bin_grams(flow, a.dt_s) / a.bags.hot_g * 100.0
    return [head] + [_span_sentence(a, flow, first, last) for first, last, _ in spans(bins_pct)]
