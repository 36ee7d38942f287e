"""The report's figures as PNG bytes: the paper's Fig. 7 and Fig. 8, the cold/hot inputs, the phases.

Matplotlib's Agg backend, no display needed; each function draws one figure from the
Outcome alone, so the HTML can embed them and a notebook can call them the same way.
"""

from __future__ import annotations

import numpy as np

from postproc import names
from postproc.report.figure import plt, png
from postproc.report.render import COLOURS
from postproc.report.labels import EFFECT_LABELS
from postproc.report.residual_plots import residual_figure
from postproc.results.analysis import EFFECTS, Outcome

COLD, HOT = "#2d6cb5", "#c8462f"


def increase_over_time(o: Outcome) -> bytes:
    """Fig. 7: cumulative cold-phase excess per effect (stacked) and their sum against the measured curve."""
    curves = o.derived.curves
    t = curves["time_in_phase_s"].to_numpy()
    figure, axis = plt.subplots(figsize=(9, 4.6))
    axis.stackplot(t, *[curves[e].to_numpy() for e in EFFECTS], labels=[EFFECT_LABELS[e] for e in EFFECTS],
                   colors=[COLOURS[e] for e in EFFECTS], alpha=0.85, linewidth=0)
    axis.plot(t, curves["model_total"], color="black", linewidth=1.6, label="model total")
    if "measured" in curves:
        axis.plot(t, curves["measured"], color="#1a9850", linewidth=1.6, linestyle="--",
                  label="measured (ECU fuel scaled to the bags)")
    axis.set_xlabel("time in phase [s]")
    axis.set_ylabel("cumulative fuel increase [% of hot-phase fuel]")
    axis.set_xlim(0, t[-1])
    axis.grid(alpha=0.3)
    axis.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
    km = curves["cold_distance_km"].to_numpy()
    top = axis.secondary_xaxis("top", functions=(lambda x: np.interp(np.asarray(x, dtype=float), t, km),
                                                 lambda d: np.interp(np.asarray(d, dtype=float), km, t)))
    top.set_xticks(np.arange(0, np.floor(curves["cold_distance_km"].iloc[-1]) + 1))  # none past the end
    top.set_xlabel("cold-phase distance [km]")
    return png(figure)


def contributions_by_distance(o: Outcome) -> bytes:
    """Fig. 8: stacked contributions over the first d km at six distances, and the share pie."""
    rows = o.derived.per_distance
    figure, (bars, pie) = plt.subplots(1, 2, figsize=(10, 4.4), gridspec_kw={"width_ratios": [1.6, 1]})
    x = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    for k, e in enumerate(EFFECTS):
        values = np.array([r[f"{e}_pct"] for r in rows])
        bars.bar(x, values, bottom=bottom, color=COLOURS[e], label=EFFECT_LABELS[e], width=0.65)
        if all(f"{e}_lo_pct" in r for r in rows):  # each share's interval at its segment's top (intervals.py)
            top = bottom + values
            spread = [values - [r[f"{e}_lo_pct"] for r in rows], [r[f"{e}_hi_pct"] for r in rows] - values]
            bars.errorbar(x - 0.24 + 0.16 * k, top, yerr=np.maximum(spread, 0.0), fmt="none", ecolor="#333",
                          elinewidth=0.8, capsize=2, label="interval" if k == 0 else None)
        bottom += values
    for k, r in enumerate(rows):
        bars.text(k, bottom[k], f"{r['total_pct']:.1f}", ha="center", va="bottom", fontsize=8)
        if "measured_pct" in r:
            bars.plot([k - 0.35, k + 0.35], [r["measured_pct"]] * 2, color="#1a9850", linewidth=2,
                      label="measured" if k == 0 else None)
    bars.set_xticks(x, [f"{r['distance_km']:.2f}".rstrip("0").rstrip(".") for r in rows])
    bars.set_xlabel("first d km of the cold phase")
    bars.set_ylabel("fuel increase [% of hot-phase fuel over the same km]")
    bars.grid(axis="y", alpha=0.3)
    bars.legend(fontsize=8)
    shares = o.derived.shares_pct
    positive = [e for e in EFFECTS if shares[e] > 0]
    pie.pie([shares[e] for e in positive], labels=[EFFECT_LABELS[e] for e in positive],
            colors=[COLOURS[e] for e in positive], autopct="%1.0f %%", startangle=90, counterclock=False,
            textprops={"fontsize": 8})
    pie.set_title(f"share of the model's +{shares['model_total']:.1f} %", fontsize=10)
    return png(figure)


def cold_vs_hot_inputs(o: Outcome) -> bytes:
    a = o.analysis
    """What drives each effect: oil and coolant temperature, spark retard, EVO, cold against hot."""
    t = a.cold["time_in_phase_s"].to_numpy()
    panels = [(names.OIL, "oil sump temperature [degC]"), (names.COOLANT, "coolant temperature [degC]"),
              (names.SPARK_RETARD, "spark retard from MBT [deg]"), (names.EVO, "exhaust valve opening [deg ABDC]")]
    figure, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for axis, (column, label) in zip(axes.flat, panels):
        axis.plot(t, a.cold[column], color=COLD, linewidth=1.1, label="cold phase")
        axis.plot(t, a.hot[column], color=HOT, linewidth=1.1, label="hot phase")
        axis.set_ylabel(label, fontsize=9)
        axis.grid(alpha=0.3)
    evo_ref = a.model.evo_reference_deg
    if np.isscalar(evo_ref):
        axes[1, 1].axhline(evo_ref, color="grey", linestyle=":", linewidth=1, label="hot reference")
    axes[0, 0].legend(fontsize=8)
    axes[1, 1].legend(fontsize=8)
    for axis in axes[1]:
        axis.set_xlabel("time in phase [s]")
    figure.tight_layout()
    return png(figure)


def phases_against_schedule(o: Outcome) -> bytes:
    a = o.analysis
    """Vehicle speed of the cold test and its hot repeat over the cycle's trace, the phases marked."""
    t = a.cold["time_in_phase_s"].to_numpy()
    cycle = a.cycle
    schedule = cycle.speed_kmh(a.dt_s)
    label = "UDDS 0-505 s" if cycle.name == "ftp75" else cycle.label
    figure, axes = plt.subplots(2, 1, figsize=(10, 4.8), sharex=True)
    for axis, phase, table, colour in ((axes[0], a.cold_phase, a.cold, COLD), (axes[1], a.hot_phase, a.hot, HOT)):
        for entry in o.derived.per_phase[1:]:
            axis.axvline(entry["start_s"], color="#888", linewidth=0.8, linestyle=":")
        axis.plot(t, schedule, color="grey", linewidth=2.5, alpha=0.5, label=f"schedule ({label})")
        axis.plot(t, table[names.VEHICLE_SPEED], color=colour, linewidth=0.9, label=f"{phase.role} phase")
        axis.set_ylabel("speed [km/h]")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, loc="upper right")
        axis.set_title(f"{phase.role}: {phase.start_s:.1f}-{phase.end_s:.1f} s of {phase.source.name}, "
                       f"r = {phase.correlation:.4f}, rms {phase.rms_error_kmh:.2f} km/h", fontsize=9)
    axes[1].set_xlabel("time in phase [s]")
    figure.tight_layout()
    return png(figure)


def per_phase(o: Outcome) -> bytes:
    """Each phase's cold penalty, stacked by effect, against its bags (% of that phase's hot bag)."""
    rows = o.derived.per_phase
    figure, axis = plt.subplots(figsize=(9, 4.2))
    x = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    for e in EFFECTS:
        values = np.array([r[f"{e}_pct"] for r in rows])
        axis.bar(x, values, bottom=bottom, color=COLOURS[e], label=EFFECT_LABELS[e], width=0.6)
        bottom += values
    axis.scatter(x, [r["measured_pct"] for r in rows], color="#1a9850", marker="_", s=900, linewidths=2.5,
                 label="measured (bags)", zorder=3)
    axis.set_xticks(x, [str(r["phase"]) for r in rows])
    axis.axhline(0.0, color="black", linewidth=0.6)
    axis.set_ylabel("cold over hot [% of the phase's hot bag]")
    axis.grid(alpha=0.3, axis="y")
    axis.legend(fontsize=8)
    return png(figure)


FIGURES = {
    "increase_over_time": increase_over_time,
    "contributions_by_distance": contributions_by_distance,
    "cold_vs_hot_inputs": cold_vs_hot_inputs,
    "phases": phases_against_schedule,
}  # per_phase only for a cycle of several phases (html.py)


def draw(name: str, o: Outcome) -> bytes:
    """One of the figures report.html shows (html.figure_names), by its name: wherever it is drawn, the same PNG."""
    if name == "per_phase":
        return per_phase(o)
    if name == "residual":
        assert o.residual is not None  # named only where the loop has a result (html.figure_names)
        return residual_figure(o.residual)
    return FIGURES[name](o)
