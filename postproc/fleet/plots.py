"""The fleet page's figures as PNG bytes, from the fleet table (finished runs only).

Against ambient: every run is a point, COPERT's excess over the same distance the line.
Against trip distance: the median run of each ambient band, solid where it was
measured (the cold phase), dashed where it is extrapolated (``trips``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc.fleet import copert, trips
from postproc.report.render import COLOURS, plt, png
from postproc.results.analysis import DISTANCES_KM, EFFECT_LABELS, EFFECTS

MEASURED, MODEL, REFERENCE = "#1a1a1a", "#7f7f7f", "#1a9850"
BAND_COLOURS = ("#2d6cb5", "#8c6bb1", "#c8462f")
LONG_TRIPS_KM = (8.0, 12.0, 16.0, 20.0, 24.0)
PANELS = (("measured", "measured (bags)"), ("total", "model total"), *((e, EFFECT_LABELS[e]) for e in EFFECTS))


def _fit(axis: plt.Axes, x: np.ndarray, y: np.ndarray, colour: str) -> None:
    """A least-squares line through the points, over their range."""
    if np.unique(x).size >= 2:
        slope, intercept = np.polyfit(x, y, 1)
        span = np.array([x.min(), x.max()])
        axis.plot(span, intercept + slope * span, color=colour, linewidth=1, alpha=0.8)


def penalty_vs_ambient(ok: pd.DataFrame) -> bytes:
    """Cold-phase excess against ambient: measured and model with COPERT (left), each effect (right)."""
    ok = ok.dropna(subset=["ambient_degc"])
    t = ok["ambient_degc"].to_numpy()
    figure, (total, effects) = plt.subplots(1, 2, figsize=(11, 4.4), sharex=True)
    total.scatter(t, ok["measured_pct"], color=MEASURED, s=18, label="measured (bags)", zorder=3)
    total.scatter(t, ok["model_total_pct"], color=MODEL, marker="s", s=14, label="model total (4 effects)", zorder=3)
    _fit(total, t, ok["measured_pct"].to_numpy(), MEASURED)
    _fit(total, t, ok["model_total_pct"].to_numpy(), MODEL)
    line = np.linspace(t.min(), t.max(), 50)
    phase_km = float(ok["cold_distance_km"].median())
    total.plot(line, copert.cold_excess_pct(phase_km, line), color=REFERENCE, linewidth=2, linestyle="--",
               label=f"COPERT, a {phase_km:.1f} km trip started cold")
    total.set_ylabel("cold-phase excess [% of hot-phase fuel]")
    total.legend(fontsize=8)
    for e in EFFECTS:
        effects.scatter(t, ok[f"{e}_pct"], color=COLOURS[e], s=14, label=EFFECT_LABELS[e], zorder=3)
        _fit(effects, t, ok[f"{e}_pct"].to_numpy(), COLOURS[e])
    ops = ok["operating_points_pct"].notna().to_numpy()
    if ops.any():
        effects.scatter(t[ops], ok.loc[ops, "operating_points_pct"], facecolors="none", edgecolors=MODEL, s=16,
                        label="operating points (beyond the paper)", zorder=3)
    effects.set_ylabel("share of the excess [pt of hot-phase fuel]")
    effects.legend(fontsize=8)
    for axis in (total, effects):
        axis.set_xlabel("ambient temperature [°C]")
        axis.grid(alpha=0.3)
        axis.set_ylim(bottom=min(0.0, axis.get_ylim()[0]))
    figure.tight_layout()
    return png(figure)


def penalty_vs_distance(ok: pd.DataFrame) -> bytes:
    """Excess of a trip started cold against its length, per ambient band, one panel per share."""
    bands = trips.band_of(ok["ambient_degc"])
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.6), sharex=True)
    for axis, (share, title) in zip(axes.flat, PANELS):
        for (low, high, label), colour in zip(trips.BANDS, BAND_COLOURS):
            runs = ok[bands == label]
            if runs.empty:
                continue
            end_km = float(runs["cold_distance_km"].median())
            inside = [km for km in DISTANCES_KM if km < end_km] + [end_km]
            measured = [float(trips.penalty_pct(runs, share, km).median()) for km in inside[:-1]]
            measured.append(float(trips.phase_share(runs, share).median()))
            beyond = [float(trips.penalty_pct(runs, share, km).median()) for km in LONG_TRIPS_KM]
            axis.plot(inside, measured, color=colour, marker="o", markersize=3, linewidth=1.6,
                      label=f"{label} ({len(runs)} runs)" if axis is axes[0, 0] else None)
            axis.plot([end_km, *LONG_TRIPS_KM], [measured[-1], *beyond], color=colour, linewidth=1.2, linestyle="--")
            if share in ("measured", "total"):
                km = np.linspace(1.0, LONG_TRIPS_KM[-1], 60)
                axis.plot(km, copert.cold_excess_pct(km, runs["ambient_degc"].mean()), color=colour, linewidth=1,
                          linestyle=":", alpha=0.9)
        for km in trips.URBAN_TRIPS:
            axis.axvline(km, color="grey", linewidth=0.8, alpha=0.5)
        axis.set_title(title, fontsize=10)
        axis.set_xscale("log")
        axis.set_xticks([1, 2, 3, 5, 8, 12, 24], ["1", "2", "3", "5", "8", "12", "24"])
        axis.grid(alpha=0.3)
        axis.set_ylim(bottom=0.0)
    axes[0, 0].legend(fontsize=7, title="ambient (median run)", title_fontsize=7)
    axes[0, 1].plot([], [], color="grey", linestyle=":", label="COPERT at the band's mean ambient")
    axes[0, 1].plot([], [], color="grey", linestyle="--", label="beyond the cold phase: warm (lower bound)")
    axes[0, 1].legend(fontsize=7)
    for axis in axes[1]:
        axis.set_xlabel("trip length, started cold [km]")
    for axis in axes[:, 0]:
        axis.set_ylabel("excess [% of the same trip hot]")
    figure.tight_layout()
    return png(figure)
