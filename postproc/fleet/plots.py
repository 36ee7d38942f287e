"""The fleet page's figures as PNG bytes, from the fleet table (finished runs only).

Against ambient: every run is a point (one marker per cycle), COPERT's excess over the same
distance the line (one per cycle's cold-test distance).
Against trip distance: the median run of each cycle and ambient band, solid where it was
measured (the cold test, with its phases' ends marked), dashed where it is extrapolated (``trips``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc.fleet import copert, trips
from postproc.report.figure import plt, png
from postproc.report.render import COLOURS
from postproc.batch.schema import FLEET_DISTANCES_KM
from postproc.report.labels import EFFECT_LABELS
from postproc.results.analysis import EFFECTS

MEASURED, MODEL, REFERENCE = "#1a1a1a", "#7f7f7f", "#1a9850"
BAND_COLOURS = ("#2d6cb5", "#8c6bb1", "#c8462f")
LONG_TRIPS_KM = (8.0, 12.0, 16.0, 20.0, 24.0, 32.0, 40.0)
CYCLE_MARKERS = ("o", "s", "^", "D", "v", "P")
TICKS_KM = (1, 2, 3, 5, 8, 12, 24, 40)
PANELS = (("measured", "measured (bags)"), ("total", "model total"), *((e, EFFECT_LABELS[e]) for e in EFFECTS))


def _fit(axis: plt.Axes, x: np.ndarray, y: np.ndarray, colour: str) -> None:
    """A least-squares line through the points, over their range."""
    if np.unique(x).size >= 2:
        slope, intercept = np.polyfit(x, y, 1)
        span = np.array([x.min(), x.max()])
        axis.plot(span, intercept + slope * span, color=colour, linewidth=1, alpha=0.8)


def _against_ambient(total: plt.Axes, ok: pd.DataFrame) -> None:
    """Measured and model total per run, a marker per cycle, with COPERT over each cycle's cold-test distance."""
    cycles = trips.cycle_of(ok)
    several = cycles.nunique() > 1
    line = np.linspace(ok["ambient_degc"].min(), ok["ambient_degc"].max(), 50)
    for (cycle, runs), marker, dash in zip(ok.groupby(cycles, sort=False), CYCLE_MARKERS, ("--", "-.", ":", "--")):
        named = f", {cycle}" if several else ""
        t = runs["ambient_degc"].to_numpy()
        total.scatter(t, runs["measured_pct"], color=MEASURED, marker=marker, s=18, label=f"measured (bags){named}",
                      zorder=3)
        total.scatter(t, runs["model_total_pct"], color=MODEL, marker=marker, s=14,
                      label=f"model total (4 effects){named}", zorder=3)
        _fit(total, t, runs["measured_pct"].to_numpy(), MEASURED)
        _fit(total, t, runs["model_total_pct"].to_numpy(), MODEL)
        km = float(runs["cold_distance_km"].median())
        total.plot(line, copert.cold_excess_pct(km, line), color=REFERENCE, linewidth=2, linestyle=dash,
                   label=f"COPERT, a {km:.1f} km trip started cold{named}")


def penalty_vs_ambient(ok: pd.DataFrame) -> bytes:
    """Cold-phase excess against ambient: measured and model with COPERT (left), each effect (right)."""
    ok = ok.dropna(subset=["ambient_degc"])
    t = ok["ambient_degc"].to_numpy()
    figure, (total, effects) = plt.subplots(1, 2, figsize=(11, 4.4), sharex=True)
    _against_ambient(total, ok)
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


def _one_group(axis: plt.Axes, runs: pd.DataFrame, share: str, *, style: tuple[str, str, str | None],
               copert_line: bool) -> None:
    """One cycle and band's median run: measured over its cold test (phase ends ticked), dashed beyond;
    ``style``: colour, marker and legend label; ``copert_line``: COPERT at its mean ambient too (once per band)."""
    colour, marker, label = style
    end_km = float(runs["cold_distance_km"].median())
    inside = [km for km in FLEET_DISTANCES_KM if km < end_km]
    points = [(km, float(trips.penalty_pct(runs, share, km).median())) for km in inside]
    points = [(km, v) for km, v in points if np.isfinite(v)]
    points += [(end_km, float(trips.phase_share(runs, share).median()))]
    beyond = [(km, float(trips.penalty_pct(runs, share, km).median())) for km in LONG_TRIPS_KM if km > end_km]
    axis.plot(*zip(*points), color=colour, marker=marker, markersize=3, linewidth=1.6, label=label)
    if beyond:
        axis.plot(*zip(points[-1], *beyond), color=colour, linewidth=1.2, linestyle="--")
    for _, km in trips.phase_ends(runs)[:-1]:  # the cold test's own end is the last point already
        axis.axvline(km, ymax=0.06, color=colour, linewidth=1.2)
    if copert_line and share in ("measured", "total"):
        line_km = np.linspace(1.0, LONG_TRIPS_KM[-1], 60)
        axis.plot(line_km, copert.cold_excess_pct(line_km, runs["ambient_degc"].mean()), color=colour, linewidth=1,
                  linestyle=":", alpha=0.9)


def penalty_vs_distance(ok: pd.DataFrame) -> bytes:
    """Excess of a trip started cold against its length, per cycle and ambient band, one panel per share."""
    groups = trips.groups(ok)
    cycles = list(dict.fromkeys(cycle for cycle, _, _ in groups))
    colours = {label: colour for (_, _, label), colour in zip(trips.BANDS, BAND_COLOURS)}
    figure, axes = plt.subplots(2, 3, figsize=(12, 6.6), sharex=True)
    for axis, (share, title) in zip(axes.flat, PANELS):
        drawn: set[str] = set()
        for cycle, band, runs in groups:
            named = f"{band}, {cycle}" if len(cycles) > 1 else band
            marker = CYCLE_MARKERS[cycles.index(cycle) % len(CYCLE_MARKERS)]
            label = f"{named} ({len(runs)} runs)" if axis is axes[0, 0] else None
            _one_group(axis, runs, share, style=(colours[band], marker, label), copert_line=band not in drawn)
            drawn.add(band)
        for km in trips.URBAN_TRIPS:
            axis.axvline(km, color="grey", linewidth=0.8, alpha=0.5)
        axis.set_title(title, fontsize=10)
        axis.set_xscale("log")
        axis.set_xticks(TICKS_KM, [str(km) for km in TICKS_KM])
        axis.grid(alpha=0.3)
        axis.set_ylim(bottom=0.0)
    axes[0, 0].legend(fontsize=7, title="ambient (median run)", title_fontsize=7)
    axes[0, 1].plot([], [], color="grey", linestyle=":", label="COPERT at the band's mean ambient")
    axes[0, 1].plot([], [], color="grey", linestyle="--", label="beyond the cold test: warm (lower bound)")
    axes[0, 1].plot([], [], color="grey", marker="|", linestyle="none", markersize=8, label="a phase's end")
    axes[0, 1].legend(fontsize=7)
    for axis in axes[1]:
        axis.set_xlabel("trip length, started cold [km]")
    for axis in axes[:, 0]:
        axis.set_ylabel("excess [% of the same trip hot]")
    figure.tight_layout()
    return png(figure)
