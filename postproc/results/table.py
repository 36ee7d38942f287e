"""The paper's Table 1 as keyed rows (their English labels and the paper's column are report/labels.py's).

Pure functions of an ``Analysis`` (and, for the loop's rows, of its ``ResidualResult``): the
bags, the hot simulation, then each effect added in turn; the rows beyond the paper beside it.
"""

from __future__ import annotations

from dataclasses import replace

from postproc.residual.result import ResidualResult
from postproc.results import structural
from postproc.results.analysis import Analysis, TableRow


def table(a: Analysis, effect_g: dict[str, float], joint_pct: dict[str, dict]) -> tuple[TableRow, ...]:
    """The paper's Table 1: bags, hot simulation, adjusted, then each effect added in turn."""
    bags, model = a.bags, a.model
    hot_sim_g = float(model.hot_raw_g_s.sum() * a.dt_s)
    rows = [
        TableRow(key="cold_bag", fuel_g=bags.cold_g, increase_pct=(bags.cold_g / bags.hot_g - 1) * 100),
        TableRow(key="hot_bag", fuel_g=bags.hot_g, increase_pct=0.0),
        TableRow(key="hot_simulation", fuel_g=hot_sim_g, increase_pct=(hot_sim_g / bags.hot_g - 1) * 100,
                 note=f"hot map along the hot phase's operating points; {abs(hot_sim_g / bags.hot_g - 1) * 100:.2f} % "
                      f"{'below' if hot_sim_g < bags.hot_g else 'above'} the hot bag"),
        TableRow(key="hot_simulation_adjusted", fuel_g=bags.hot_g, increase_pct=0.0,
                 note=f"scaled by {model.hot_scale:.4f} to the hot bag"),
    ]
    total_g = bags.hot_g
    for e, g in effect_g.items():
        total_g += g
        rows.append(TableRow(key=e, fuel_g=total_g, increase_pct=(total_g / bags.hot_g - 1) * 100))
    gap = (total_g / bags.cold_g - 1) * 100
    rows[-1] = replace(rows[-1], note=f"model cold phase, {abs(gap):.2f} % {'below' if gap < 0 else 'above'} "
                                      "the cold bag" + structural.table_note(joint_pct))
    return tuple(rows)


def beyond_rows(a: Analysis) -> tuple[TableRow, ...]:
    """Rows the paper's Table 1 has no term for, each its own share of the hot bag (not cumulative)."""
    op = a.model.operating_points_g_s
    if op is None:
        return ()
    g = float(op.sum() * a.dt_s)
    chosen_by = a.model.options
    rows = [row for effect, chosen, what in (("lubricant", chosen_by.friction_temperature, "friction temperature"),
                                             ("catalyst_evvt", chosen_by.evo_loss, "EVO loss"),
                                             ("engine_hardware", chosen_by.wall_temperature, "wall temperature"))
            if effect in a.alternatives
            for row in _alternative_rows(a, effect, chosen, what)]
    return (*rows, TableRow(key="operating_points", fuel_g=g, increase_pct=g / a.bags.hot_g * 100.0,
                            note="hot map along the cold phase's speed and torque minus along the hot phase's, same "
                                 "time in phase, scaled to the hot bag: raised idle, converter slip, other gears"))


def _alternative_rows(a: Analysis, effect: str, chosen: str, what: str) -> list[TableRow]:
    """The share under each choice not taken, beside the one in Table 1 (not added to anything)."""
    used = a.alternatives[effect][chosen]
    return [TableRow(key=effect, fuel_g=share * a.bags.hot_g / 100.0, increase_pct=share, choice=(what, other),
                     note=f"{share - used:+.2f} pt against the {chosen} form used above")
            for other, share in a.alternatives[effect].items() if other != chosen]


def loop_table(a: Analysis, rows: tuple[TableRow, ...], r: ResidualResult | None) -> tuple[TableRow, ...]:
    """The report's Table 1 with each effect the residual loop added as a new row (the table itself when none)."""
    if r is None or not r.added:
        return rows
    out = list(rows)
    total_g, hot = out[-1].fuel_g, a.bags.hot_g
    out[-1] = replace(out[-1], note=out[-1].note + " (the paper's model)")
    for e in r.added:
        inside = f"; {e.in_row_pct:+.2f} pt of it already in the operating-points row" if e.in_row_pct else ""
        total_g += (e.share_pct - e.in_row_pct) * hot / 100.0
        out.append(TableRow(key=e.candidate.name, fuel_g=total_g, increase_pct=(total_g / hot - 1.0) * 100.0,
                            candidate=e.candidate.label,
                            note=f"{e.share_text()}; {e.reading}{inside}"))
    gap = (total_g / a.bags.cold_g - 1.0) * 100.0
    out[-1] = replace(out[-1], note=out[-1].note + f"; model cold phase after the loop, {abs(gap):.2f} % "
                                                   f"{'below' if gap < 0 else 'above'} the cold bag")
    return tuple(out)
