"""The residual figure as PNG bytes: before and after over time in phase and over distance,
instantaneous and cumulative, and how each candidate scored.

Agg backend, drawn from the ``ResidualResult`` alone, like the report's other figures.
"""

from __future__ import annotations

import numpy as np

from postproc.report.figure import plt, png
from postproc.residual.result import ResidualResult

BEFORE, AFTER, SHIFT = "#9a9a9a", "#1b1b1b", "#7fa6c9"
EFFECT_COLOURS = ("#1a9850", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#a6761d")
MG_PER_G = 1000.0


def _cumulative(axis: plt.Axes, x: np.ndarray, r: ResidualResult, label: str) -> None:
    curves = r.curves()
    band = r.max_rms_pct
    axis.axhspan(-band, band, color="#f1f1f1", zorder=0, label=f"+-{band:g} pt (RMS tolerance)")
    axis.axhline(0.0, color="#cccccc", linewidth=0.8)
    axis.plot(x, curves["before_cum_pct"], color=BEFORE, linewidth=1.6, label="before: measured - Table 1's model")
    axis.plot(x, curves["operating_points_cum_pct"], color=SHIFT, linewidth=1.0, linestyle=":",
              label="of which Table 1's operating-points row")
    if r.added:
        axis.plot(x, curves["model_shift_cum_pct"], color=SHIFT, linewidth=1.4, linestyle="-.",
                  label="the model's reading fitted with the effects")
    for e, colour in zip(r.added, EFFECT_COLOURS):
        axis.plot(x, curves[f"{e.candidate.name}_cum_pct"], color=colour, linewidth=1.2, linestyle="--",
                  label=f"{e.candidate.label} (added)")
    axis.plot(x, curves["after_cum_pct"], color=AFTER, linewidth=1.8,
              label="after: with the added effects" if r.added else "after = before: nothing added")
    axis.set_xlabel(label)
    axis.set_ylabel("cumulative residual [% of hot-phase fuel]")
    axis.set_xlim(x[0], x[-1])
    axis.grid(alpha=0.3)


def residual_figure(r: ResidualResult) -> bytes:
    """Four panels: cumulative over time, cumulative over distance, instantaneous, candidate scores."""
    figure, axes = plt.subplots(2, 2, figsize=(11, 7.6))
    res = r.residual
    _cumulative(axes[0, 0], res.time_in_phase_s, r, "time in phase [s]")
    _cumulative(axes[0, 1], res.distance_km, r, "cold-phase distance [km]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3, fontsize=8, frameon=False)

    instant = axes[1, 0]
    for flow, colour, label in ((res.flow_g_s, BEFORE, "before"), (r.after_g_s, AFTER, "after")):
        mid_s, mean_g_s = r.binned_g_s(flow)
        instant.step(mid_s, mean_g_s * MG_PER_G, where="mid", color=colour, linewidth=1.2, label=label)
    instant.axhline(0.0, color="#cccccc", linewidth=0.8)
    instant.set_xlabel("time in phase [s]")
    instant.set_ylabel("residual flow, 10 s means [mg/s]")
    instant.set_xlim(0, res.time_in_phase_s[-1])
    instant.grid(alpha=0.3)
    instant.legend(fontsize=8)

    _scores(axes[1, 1], r)
    figure.tight_layout()
    return png(figure)


def _scores(axis: plt.Axes, r: ResidualResult) -> None:
    """Each candidate's out-of-sample gain (against the chosen set without it), against the bar to enter."""
    labels = [o.candidate.label for o in r.outcomes]
    gains = [max(r.gains.get(o.candidate.name, 0.0), 0.0) * 100.0 for o in r.outcomes]
    colours = ["#1a9850" if o.status == "added" else ("#dddddd" if o.status in ("not recorded", "no signal")
                                                      else "#bf5b5b") for o in r.outcomes]
    y = np.arange(len(labels))
    axis.barh(y, gains, color=colours)
    for k, o in enumerate(r.outcomes):
        axis.text(gains[k] + 1.0, k, o.status, va="center", fontsize=7)
    axis.axvline(r.min_gain * 100.0, color="black", linestyle="--", linewidth=1, label="bar to enter")
    axis.set_yticks(y, labels, fontsize=8)
    axis.invert_yaxis()
    axis.set_xlim(0, 110)
    axis.set_xlabel("held-out error it removes [%]")
    axis.legend(fontsize=8, loc="lower right")
    axis.grid(axis="x", alpha=0.3)
