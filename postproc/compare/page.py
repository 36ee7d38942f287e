"""``compare.html`` and ``summary.json``: each comparison's differences, intervals and verdicts, with figures."""

from __future__ import annotations

import json
from html import escape
from pathlib import Path

import numpy as np

from postproc.compare.result import Group
from postproc.compare.stats import REAL, Difference
from postproc.report.figure import plt, png
from postproc.report.render import STYLE, img, table
from postproc.report.labels import EFFECT_LABELS
from postproc.results.analysis import EFFECTS

LABELS = EFFECT_LABELS | {"model_total": "model total", "measured": "measured (bags)"}
Comparison = tuple[Group, dict[str, Difference], dict[str, dict[str, Difference]]]


def effects_figure(comparisons: list[Comparison]) -> bytes:
    """Each share's difference against the first group with its interval; a real one in red."""
    keys = list(comparisons[0][1])
    figure, axis = plt.subplots(figsize=(9, 0.55 * len(keys) * len(comparisons) + 1.2))
    for k, (group, diffs, _) in enumerate(comparisons):
        y = np.arange(len(keys)) + 0.8 * k / max(len(comparisons), 1)
        for yk, key in zip(y, keys):
            d = diffs[key]
            axis.errorbar(d.value, yk, xerr=d.halfwidth, fmt="o", capsize=3,
                          color="#c8462f" if d.verdict == REAL else "#555",
                          label=group.label if key == keys[0] else None)
    axis.axvline(0.0, color="black", linewidth=0.7)
    axis.set_yticks(np.arange(len(keys)), [LABELS[k] for k in keys])
    axis.invert_yaxis()
    axis.set_xlabel("difference against the first [pt of the hot bag]; red: a real difference")
    axis.grid(alpha=0.3, axis="x")
    axis.legend(fontsize=8)
    return png(figure)


def distance_figure(comparisons: list[Comparison]) -> bytes:
    """Each effect's difference over the first d km, with its interval as a band."""
    figure, axes = plt.subplots(1, len(EFFECTS), figsize=(12, 3.4), sharex=True)
    for axis, e in zip(axes, EFFECTS):
        for group, _, by_distance in comparisons:
            labels = [d for d, row in by_distance.items() if e in row]
            x = np.arange(len(labels))
            value = np.array([by_distance[d][e].value for d in labels])
            hw = np.array([by_distance[d][e].halfwidth for d in labels])
            axis.plot(x, value, marker="o", markersize=3, label=group.label)
            axis.fill_between(x, value - hw, value + hw, alpha=0.2)
            axis.set_xticks(x, labels, rotation=60, fontsize=7)
        axis.axhline(0.0, color="black", linewidth=0.6)
        axis.set_title(EFFECT_LABELS[e], fontsize=9)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("difference [pt]")
    axes[0].legend(fontsize=7)
    figure.tight_layout()
    return png(figure)


def summary(base: Group, comparisons: list[Comparison], cycle: str) -> dict:
    return {"cycle": cycle, "base": {"label": base.label, "runs": [s.name for s in base.samples]},
            "comparisons": [{"label": g.label, "runs": [s.name for s in g.samples],
                             "effects": {k: d.as_dict() for k, d in diffs.items()},
                             "changed": [k for k, d in diffs.items() if d.verdict == REAL],
                             "per_distance": {dist: {k: d.as_dict() for k, d in row.items()}
                                              for dist, row in by_distance.items()}}
                            for g, diffs, by_distance in comparisons]}


def _section(group: Group, diffs: dict[str, Difference]) -> str:
    rows = [[escape(LABELS[k]), f"{d.base.mean:+.2f}", f"{d.other.mean:+.2f}", f"{d.value:+.2f}",
             f"[{d.value - d.halfwidth:+.2f}, {d.value + d.halfwidth:+.2f}]", escape(d.verdict)]
            for k, d in diffs.items()]
    classes = ["total" if d.verdict == REAL else "" for d in diffs.values()]
    head = ["share", "first [%]", group.label + " [%]", "difference [pt]", "95 % interval", "verdict"]
    title = f"<h2>{escape(group.label)} against the first ({len(group.samples)} run(s))</h2>"
    return title + table(head, rows, classes)


def render(base: Group, comparisons: list[Comparison], cycle: str) -> str:
    sections = "".join(_section(g, diffs) for g, diffs, _ in comparisons)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Compared: {escape(base.label)}</title>
<style>{STYLE}</style></head><body>
<h1>Did the change move the cold penalty?</h1>
<p class="sub">first: {escape(base.label)} ({len(base.samples)} run(s)) &middot; cycle {escape(cycle)}</p>
{sections}
<p class="note">Each share in % of its run's hot bag, a group's mean over its runs. The interval combines the shares'
own intervals, the bags' noise on the measured increase and, where a group has repeats, their test-to-test spread
(docs/compare.md); a difference outside it is real, one inside is within what repeated tests vary by.</p>
<h2>Differences per effect</h2>
{img(effects_figure(comparisons), "difference of each share with its interval")}
<h2>Differences over the first d km</h2>
{img(distance_figure(comparisons), "difference of each effect per distance")}
</body></html>
"""


def write(out: Path, base: Group, comparisons: list[Comparison], cycle: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    page, data = out / "compare.html", out / "summary.json"
    page.write_text(render(base, comparisons, cycle), encoding="utf-8")
    data.write_text(json.dumps(summary(base, comparisons, cycle), indent=1))
    return [page, data]
