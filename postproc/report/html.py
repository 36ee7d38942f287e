"""``report.html``: one self-contained page a test engineer can mail on.

No scripts, no external style sheets or fonts: the figures are PNGs inlined as data
URIs, so the file opens offline, in any browser, years from now.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Mapping
from html import escape
from importlib.metadata import version
from pathlib import Path

from postproc.report.render import STYLE, img as _img, table as _table
from postproc.report.validation import validation_section
from postproc.report.residual import section as residual_section
from postproc.report.labels import EFFECT_LABELS, paper_column, row_label
from postproc.results.analysis import EFFECTS, Analysis, Outcome, TableRow

REPORT_NAME = "report.html"


def _table1(o: Outcome) -> str:
    a, d = o.analysis, o.derived
    density = a.bags.density_kg_per_l or a.engine.fuel.density_kg_per_l
    rows, classes = [], []
    intervals = d.intervals_pct
    for k, (r, paper) in enumerate(zip(d.table, paper_column(d.table))):
        label = row_label(r, a.cycle)
        rows.append([escape(label), f"{r.fuel_g:.1f}", f"{r.fuel_g / 1000 / density:.3f}",
                     f"{r.increase_pct:+.2f}", escape(paper), escape(_with_interval(r, intervals))])
        classes.append("total" if k == len(d.table) - 1 else ("effect" if label.startswith("+") else ""))
    for r in d.beyond_rows:  # own shares, not added to the paper's total (results/table.py's beyond_rows)
        rows.append([escape(row_label(r, a.cycle)), f"{r.fuel_g:.1f}", f"{r.fuel_g / 1000 / density:.3f}",
                     f"{r.increase_pct:+.2f}", "-", escape(_with_interval(r, intervals))])
        classes.append("effect")
    return _table(["", "fuel [g]", "fuel [l]", "vs hot bag [%]", "paper [%]", ""], rows, classes)


def _with_interval(row: TableRow, intervals: dict[str, tuple[float, float]]) -> str:
    """An effect row's note with its share's interval (postproc/results/intervals.py) in front."""
    if row.choice is not None or row.key not in intervals:
        return row.note
    lo, hi = intervals[row.key]
    return f"share interval [{lo:.2f}, {hi:.2f}] pt" + (f"; {row.note}" if row.note else "")


def _lacks(o: Outcome) -> str:
    """What the engine file lacks and what each lack costs in each share's 95 % interval (results/shares.py)."""
    lacks = o.derived.lacks_pct
    if not lacks:
        return ""
    rows = [[escape(lack), escape(_width_costs(costs))] for lack, costs in lacks.items()]
    return ("<h3>What the engine file lacks, and what it costs the intervals</h3>"
            + _table(["what the engine file lacks", "width it adds to each 95 % interval"], rows))


def _left_open(o: Outcome) -> str:
    """What the data leave open, what each costs in each share's 95 % interval, and the measurement that would
    settle it (results/shares.py's open_costs): what a lab would add to narrow the table's intervals."""
    rows = [[escape(r["open"]), escape(_width_costs(r["width_pt"])),
             escape(r["settled_by"] or "no measurement: a choice of the model")] for r in o.derived.open_pct]
    if not rows:
        return ""
    return ("<h3>What the data leave open, and what would settle it</h3>"
            + _table(["what the data leave open", "width it adds to each 95 % interval", "settled by"], rows))


def _width_costs(costs: dict[str, float]) -> str:
    """Each share's width a lack or an open reading adds, as the two tables under Table 1 print it."""
    return ", ".join(f"{EFFECT_LABELS.get(k, k.replace('_', ' '))} {v:+.2f} pt" for k, v in costs.items()) or "none"


def _key_numbers(o: Outcome) -> str:
    s = o.derived.shares_pct
    items = [("measured (bags)", f"+{s['measured']:.1f} %"), ("model total", f"+{s['model_total']:.1f} %")]
    items += [(EFFECT_LABELS[e], f"{s[e]:+.1f} pt") for e in EFFECTS]
    return '<div class="key">' + "".join(f"<div>{escape(k)}<b>{escape(v)}</b></div>" for k, v in items) + "</div>"


def _per_distance(o: Outcome) -> str:
    rows = []
    labels = [label for _, label in o.derived.distance_ends]
    for r, label in zip(o.derived.per_distance, labels):
        cells = [f"{r['distance_km']:.2f}" + (f" ({escape(label)})" if label and len(labels) > 6 else ""),
                 f"{r['time_in_phase_s']:.0f}"]
        cells += [f"{r[f'{e}_pct']:.2f}" for e in EFFECTS] + [f"{r['total_pct']:.2f}"]
        cells.append(f"{r['measured_pct']:.2f}" if "measured_pct" in r else "-")
        rows.append(cells)
    head = ["first km", "time [s]"] + [EFFECT_LABELS[e] + " [%]" for e in EFFECTS] + ["model [%]", "measured [%]"]
    return _table(head, rows)


def _phases(a: Analysis) -> str:
    rows = []
    for p in (a.cold_phase, a.hot_phase):
        rows.append([p.role, escape(p.source.name), f"{p.start_s:.1f}", f"{p.end_s:.1f}", f"{p.distance_km:.3f}",
                     f"{p.correlation:.4f}", f"{p.rms_error_kmh:.2f}", f"{p.outside_tolerance_s:.1f}",
                     "-" if p.engine_off_before_s is None else f"{p.engine_off_before_s:.0f}"])
    head = ["phase", "file", "start [s]", "end [s]", "distance [km]", "correlation", "rms speed error [km/h]",
            "outside 2 mph / 1 s [s]", "engine off before [s]"]
    cycle = a.cycle
    if cycle.name == "ftp75":
        what = f"FTP-75 phase 1 = phase 3, the first 505 s of the UDDS, {cycle.distance_km():.3f} km"
    else:
        what = (f"{escape(cycle.label)}, {cycle.analysed_s:g} s, {cycle.distance_km():.3f} km ("
                + ", ".join(f"{escape(p.label)} {p.start_s:g}-{p.end_s:g} s" for p in cycle.analysed)
                + "), driven cold and again as the hot repeat")
    return _table(head, rows) + (f'<p class="note">Schedule: {what}. Each is where the measured speed correlates '
                                 "best with it, starting at the engine start; the phases follow by their offsets "
                                 "in the cycle's definition.</p>")


def figure_names(o: Outcome) -> tuple[str, ...]:
    """The figures this page shows, by the names plots.draw takes: what a process drawing them elsewhere draws."""
    names = ["increase_over_time", "contributions_by_distance", "cold_vs_hot_inputs", "phases"]
    names += ["per_phase"] if len(o.derived.per_phase) >= 2 else []
    return tuple(names + (["residual"] if o.residual is not None else []))


def _drawn(o: Outcome, given: Mapping[str, bytes] | None) -> dict[str, bytes]:
    """Every figure of the page: those ``given`` (drawn in another process), the others drawn here."""
    figures = dict(given or {})
    missing = [name for name in figure_names(o) if name not in figures]
    if missing:
        from postproc.report import plots  # here: a page whose figures were drawn elsewhere needs no matplotlib
        figures.update((name, plots.draw(name, o)) for name in missing)
    return figures


def _per_phase(o: Outcome, figures: Mapping[str, bytes]) -> str:
    """Table 1 per phase (results/distances.py's per_phase): where in the cycle the cold penalty sits."""
    if len(o.derived.per_phase) < 2:
        return ""
    rows = []
    for r in o.derived.per_phase:
        cells = [escape(str(r["phase"])), f"{r['start_s']:.0f}-{r['end_s']:.0f}", f"{r['distance_km']:.2f}",
                 f"{r['cold_bag_g']:.1f}", f"{r['hot_bag_g']:.1f}", f"{r['measured_pct']:+.2f}"]
        cells += [f"{r[f'{e}_pct']:+.2f}" + (f" [{r[f'{e}_lo_pct']:.2f}, {r[f'{e}_hi_pct']:.2f}]"
                                              if f"{e}_lo_pct" in r else "") for e in EFFECTS]
        rows.append(cells + [f"{r['total_pct']:+.2f}"])
    head = ["phase", "time [s]", "km", "cold bag [g]", "hot bag [g]", "measured [%]"]
    head += [EFFECT_LABELS[e] + " [%]" for e in EFFECTS] + ["model [%]"]
    return ("<h2>Table 1 per phase</h2>" + _table(head, rows)
            + _img(figures["per_phase"], "each phase's cold penalty by effect")
            + '<p class="note">Each phase of the cold test against the same phase of the hot repeat, in % of that '
              "phase's hot bag, with each share's interval: the cold penalty sits in the first phase, the last "
              "shows what is left.</p>")


def _frames(a: Analysis) -> str:
    rows = []
    for name, q in a.frame_quality.items():
        for m in q.messages:
            rows.append([escape(name), escape(m.name), f"0x{m.frame_id:03X}", str(m.frames), str(m.valid),
                         str(m.bad_checksum), str(m.bad_dlc), str(m.bad_counter), str(m.lost)])
    return _table(["file", "message", "id", "frames", "valid", "bad checksum", "bad DLC", "repeated counter", "lost"],
                  rows)


def _parameters(o: Outcome) -> str:
    m, e, closure = o.analysis.model, o.analysis.engine, o.derived.closure
    evo = (f"{e.valves.evo_hot_deg:g} deg (engine file)" if isinstance(m.evo_reference_deg, float)
           else "the hot phase's measured ExhValveOpen")
    rows = [["engine file", escape(str(e.path))], ["engine", escape(e.name)],
            ["viscosity exponent i (eq. 2)", f"{m.viscosity_exponent:g}"], ["UA (eq. 10)", f"{m.ua_w_per_k:g} W/K"],
            ["LHV", f"{e.fuel.lhv_j_per_kg / 1e6:g} MJ/kg"], ["hot EVO reference", escape(evo)],
            ["hot simulation scale", f"{m.hot_scale:.4f}"],
            ["friction / wall temperature, EVO loss",
             escape(f"{m.options.friction_temperature} / {m.options.wall_temperature}, {m.options.evo_loss}")],
            ["bag-closing UA (paper's fit, bounded)", escape(f"{closure.ua_w_per_k:.0f} W/K: {closure.note}")]]
    return _table(["parameter", "value"], rows)


def _calibration(a: Analysis) -> str:
    """The ECU parameters the recorder uploaded at the start (daq record --calibration-snapshot)."""
    if not a.calibration:
        return ""
    pages = a.calibration.get("pages") or {}
    rows = [[escape(name), escape(str(entry.get("value"))), escape(str(entry.get("unit", "")))]
            for name, entry in a.calibration.get("parameters", {}).items()]
    where = pages.get("ecu", "unknown")  # named per the A2L's page declarations (daq/calibration/pages.py)
    if isinstance(where, int):  # runs recorded before pages were read from the A2L: the simulated ECU's numbers
        where = {0: "reference", 1: "working"}.get(where, f"page {where}")
    page = escape(where if where.startswith("page") else f"its {where} page")
    return (f"<h2>ECU calibration at the start</h2>\n{_table(['parameter', 'value', 'unit'], rows)}\n"
            f'<p class="note">Uploaded over XCP when the recording started; the ECU ran on {page}.</p>')


def render(o: Outcome, drawn: Mapping[str, bytes] | None = None) -> str:
    """The page; ``drawn``: PNGs of figure_names(o) already drawn elsewhere (postproc/figure_worker.py)."""
    a = o.analysis
    figures = _drawn(o, drawn)
    notes = "".join(f"<li>{escape(n)}</li>" for n in a.notes) or "<li>nothing to report</li>"
    files = escape(a.cold_path.name if a.cold_path == a.hot_path else f"{a.cold_path.name} + {a.hot_path.name}")
    cycle = a.cycle
    against = ("FTP-75 phase 1 (cold start) against phase 3 (hot start)" if cycle.name == "ftp75"
               else f"{escape(cycle.label)} from a cold start against its hot repeat")
    created = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Cold-phase fuel: {files}</title>
<style>{STYLE}</style></head><body>
<h1>Why the cold phase burns more fuel</h1>
<p class="sub">{files} &middot; {against} &middot;
model of Rovai &amp; Mady, Energies 2024, 17, 4093 &middot; coldphase {escape(version("coldphase"))}, {created}</p>
{_key_numbers(o)}
<h2>Table 1: fuel of the cold phase, effect by effect</h2>
{_table1(o)}
<p class="note">Paper: Rovai &amp; Mady's 1.0 l turbo GDI on E22, for comparison. Each effect is added to the one
above, in the paper's order, on the hot phase's measured operating
points at the same time in phase; the increase is against the hot bag. The part of the measured excess that comes
from the cold phase running at other operating points is not in the paper's model: it is its own row below the
model total (hot map along the cold phase's points minus along the hot phase's), not added to it.</p>
{_lacks(o)}
{_left_open(o)}
{_per_phase(o, figures)}
<h2>Increase over the cold phase (the paper's Fig. 7)</h2>
{_img(figures["increase_over_time"], "cumulative increase per effect over time")}
<h2>Contributions at {len(o.derived.per_distance)} driven distances (the paper's Fig. 8)</h2>
{_img(figures["contributions_by_distance"], "stacked contributions at six distances and the share pie")}
{_per_distance(o)}
<p class="note">Over the first d km: each effect's extra fuel in % of the hot phase's fuel over the same stretch.</p>
{residual_section(o, figures.get("residual"))}
{validation_section(o.validation)}
<h2>Cold against hot: what drives each effect</h2>
{_img(figures["cold_vs_hot_inputs"], "oil and coolant temperature, spark retard and EVO, cold and hot")}
<h2>Phases</h2>
{_phases(a)}
{_img(figures["phases"], "vehicle speed of each phase over the schedule")}
<h2>Model parameters</h2>
{_parameters(o)}
{_calibration(a)}
<p class="note">Lubricant: nu = 0.15 exp(1018.74 / (125.91 + T_oil)) (eq. 3), FMEP ratio (nu/nu_hot)^i (eq. 2),
extra torque at the crankshaft, fuel_map(n, tau + dtau) - fuel_map(n, tau). Catalyst: the hot-map fuel divided by
(1 - d_eta_g)(1 - d_evvt/180) (eq. 9, an efficiency). Hardware: UA (T_coolant,hot - T_coolant,cold) / LHV (eq. 10).
Fuel cut-off means no fuel.</p>
<h2>Data quality</h2>
<ul class="quality">{notes}</ul>
{_frames(a)}
</body></html>
"""


def write_html(o: Outcome, out: Path, drawn: Mapping[str, bytes] | None = None) -> Path:
    path = out / REPORT_NAME
    path.write_text(render(o, drawn), encoding="utf-8")
    return path
