"""The report's residual section and summary.json's ``"residual"`` entry, from an ``Outcome``.

The loop ran once in the orchestrator and its result is the Outcome's ``residual``;
a run without an ECU fuel signal has none, and ``residual_error`` says why in the one line
shown instead of a section.
"""

from __future__ import annotations

import base64
from html import escape
from typing import Any

from postproc.report.render import table as _table
from postproc.residual.result import ResidualResult
from postproc.report.labels import row_label
from postproc.results.analysis import Outcome


def _key(r: ResidualResult) -> str:
    before, after = r.before, r.after
    added = ", ".join(e.candidate.label for e in r.added) or "nothing"
    items = [("residual RMS", f"{before.rms_pct:.2f} &rarr; {after.rms_pct:.2f} pt"),
             ("end of phase", f"{before.final_pct:+.2f} &rarr; {after.final_pct:+.2f} pt"),
             ("added", escape(added)), ("readings took", f"{r.absorbed_pct:+.2f} pt"),
             ("verdict", "unexplained residual" if r.unexplained else "explained")]
    return '<div class="key">' + "".join(f"<div>{k}<b>{v}</b></div>" for k, v in items) + "</div>"


def _effects(o: Outcome, r: ResidualResult) -> str:
    if not r.added:
        return ""
    measured = o.derived.shares_pct["measured"]
    rows = [[escape(e.candidate.label), escape(e.candidate.coefficient), f"{e.coefficient:.3f} +- {e.sigma:.3f}",
             escape(e.reading), escape(e.share_text()),
             f"{e.share_pct / measured * 100.0:.0f} %", escape(e.candidate.physics)] for e in r.added]
    return _table(["effect", "coefficient", "value", "reads as", "share [pt of hot bag]",
                   "of the measured penalty", "signature"], rows)


def _candidates(r: ResidualResult) -> str:
    rows = [[escape(o.candidate.label), escape(o.status), escape(o.reason),
             escape(f"{o.candidate.bounds[0]:g}..{o.candidate.bounds[1]:g}")] for o in r.outcomes]
    return _table(["candidate", "status", "why", "bounds"], rows)


def _evidence(r: ResidualResult) -> str:
    items = "".join(f"<li>{escape(n)}</li>" for n in r.notes + [f"the readings moved: {s}" for s in r.absorbed_where])
    shares = ", ".join(f"{escape(k)} {v:+.2f}" for k, v in r.reading_shares_pct.items())
    return (f"<p>Table 1's rows under the model's reading fitted with the effects: {shares} pt.</p>"
            + (f"<ul>{items}</ul>" if items else ""))


def _table1(o: Outcome, r: ResidualResult) -> str:
    if not r.added:
        return "<p>Nothing added: Table 1 above stands.</p>"
    a = o.analysis
    density = a.bags.density_kg_per_l or a.engine.fuel.density_kg_per_l
    table = o.loop_table
    rows = [[escape(row_label(t, a.cycle)), f"{t.fuel_g:.1f}", f"{t.fuel_g / 1000 / density:.3f}",
             f"{t.increase_pct:+.2f}", escape(t.note)] for t in table]
    classes = ["effect" if t.candidate else "" for t in table]
    classes[-1] = "total"
    head = ["", "fuel [g]", "fuel [l]", "vs hot bag [%]", ""]
    return "<h3>Table 1 with the effects the loop added</h3>" + _table(head, rows, classes)


def _window(r: ResidualResult) -> str:
    """The catalyst-heating window's test, where the engine file lacks something (residual/window.py)."""
    if r.window is None or r.lack_sigma_g <= 0:
        return ""
    return (f"; while the ECU heats the catalyst ({r.window.seconds:.0f} s) the readings leave "
            f"{r.window.share_pct:+.2f} pt they cannot place, {r.window.statistic:.1f} x the bins' noise "
            f"(bar {r.max_window:g})")


def section(o: Outcome, figure: bytes | None = None) -> str:
    """The report's residual section, an <h2> and what follows it; ``figure`` its PNG where already drawn."""
    r = o.residual
    head = "<h2>Residual: what the paper's model leaves, and what explains it</h2>"
    if r is None:
        return f'{head}<p class="note">No residual: {escape(str(o.residual_error))}.</p>'
    if figure is None:
        from postproc.report.residual_plots import residual_figure  # here: only where not drawn elsewhere
        figure = residual_figure(r)
    png = base64.b64encode(figure).decode()
    op_pct = f"{r.operating_points_pct:+.2f}"
    shape = "".join(f"<li>{escape(s)}</li>" for s in r.shape)
    verdict = (f"<p><b>The residual is not explained.</b></p><ul>{shape}</ul>" if r.unexplained else
               f"<p>What is left is within the tolerances ({r.max_rms_pct:g} pt RMS, {r.max_final_pct:g} pt at the end "
               "of the phase): the paper's model's own accuracy and the bags'; the model's readings took "
               f"{r.absorbed_pct:+.2f} pt, {r.absorbed_move:.2f} x the 95 % half-width Table 1's rows leave them "
               f"(bar {r.max_move:g}), and what is left drifts {r.drift:.2f} x its noise and what the engine file "
               f"leaves open (bar {r.max_drift:g}){_window(r)}.</p>")
    return f"""{head}
{_key(r)}
{verdict}
<img alt="residual before and after, over time and distance, and the candidates' scores"
 src="data:image/png;base64,{png}">
{_effects(o, r)}
{_table1(o, r)}
<h3>Candidates</h3>
{_candidates(r)}
{_evidence(r)}
<p class="note">Residual = measured (each phase's ECU fuel scaled to its bag) minus the paper's model (Fig. 7; Table 1's
operating-points row, {op_pct} pt here, is still in it), cold minus hot at the same time in phase, in % of
the hot bag. Each candidate is an extra fuel flow computed from recorded signals through the hot map, with one
coefficient bounded by physics. The candidates are fitted together with the model's own open readings, each with its
operating-points row (any mixture of the readings its interval spans: a model term moves only as far as its data
allow), every subset scored out of sample
(five folds of interleaved 10 s bins); one more effect enters when it removes at least {r.min_gain * 100:.0f} % of the
held-out error left, and an effect whose own signals show its fuel (V x I, lambda) is in every subset. Uncertainty: the
block jackknife combined with the move from fitting it on Table 1's reading of the model.</p>
"""


def summary_entry(o: Outcome) -> dict[str, Any]:
    """summary.json's ``"residual"``."""
    return {"error": str(o.residual_error)} if o.residual is None else o.residual.summary()
