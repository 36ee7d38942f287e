"""From the facts to the Outcome: every derived value computed once, the loop's facts taken, the parts joined.

The orchestrator calls ``derive`` on its ``Analysis``, hands ``loop_facts`` to the residual
loop and joins the three with ``outcome``; nothing here keeps or changes what it reads.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from postproc.residual.facts import LoopFacts
from postproc.residual.result import ResidualResult
from postproc.results import distances, shares, table, weighted
from postproc.results.intervals import KEYS
from postproc.results.analysis import Analysis, Derived, Outcome
from postproc.results.closure import Closure


def derive(a: Analysis) -> Derived:
    """Shares, their closure, joint shares and intervals, the curves, per distance, per phase and Table 1."""
    s = shares.shares_pct(a)
    effect_g = shares.effect_g(a)
    c = shares.closure(a, s)
    closing = _closing(c, s)
    intervals = shares.intervals_at(a, -1, a.bags.hot_g, closing=closing)
    joint = shares.joint_pct(a, intervals)
    ends = distances.distance_ends(a)
    return Derived(effect_g=effect_g, shares_pct=s, closure=c, joint_pct=joint, intervals_pct=intervals,
                   interval_levels_pct=shares.interval_levels(a, closing),
                   lacks_pct=shares.lack_costs(a, intervals, closing),
                   open_pct=shares.open_costs(a, intervals, closing),
                   flows=shares.flows(a), curves=shares.curves(a), coolant_start_degc=distances.coolant_start_degc(a),
                   phase_ends_km=distances.phase_ends_km(a), hot_simulation_g=float(a.model.hot_raw_g_s.sum() * a.dt_s),
                   distance_ends=ends,
                   per_distance=distances.per_distance(a, ends, closing is not None), per_phase=distances.per_phase(a),
                   table=table.table(a, effect_g, joint), beyond_rows=table.beyond_rows(a))


def _closing(c: Closure, shares_pct: dict[str, float]) -> tuple[float, float] | None:
    """The bags' estimate of the hardware term and the measured increase, where the closure is one."""
    closing_pct = shares.closing_estimate(c)
    return None if closing_pct is None else (closing_pct, shares_pct["measured"])


def width_terms(a: Analysis, d: Derived) -> dict[str, dict[str, float]]:
    """Each term of the 95 % intervals -> each share's width it costs, pt (shares.term_costs): what makes a width
    (``bench_intervals.py`` and ``bench_external.py --widths-by-term``)."""
    return shares.term_costs(a, d.intervals_pct, _closing(d.closure, d.shares_pct))


def loop_facts(a: Analysis, d: Derived) -> LoopFacts:
    """What the residual loop reads: the phase tables, the model's flows and what they came from."""
    return LoopFacts(cold_name=a.cold_path.name, engine=a.engine, bags=a.bags, dt_s=a.dt_s, cold=a.cold, hot=a.hot,
                     model=a.model, inputs=a.inputs, cold_ecu=a.cold_ecu, hot_ecu=a.hot_ecu, scenarios=a.scenarios,
                     flows=d.flows, time_in_phase_s=a.cold["time_in_phase_s"].to_numpy(),
                     cold_distance_km=a.cold["distance_km"].to_numpy(), intervals_pct=d.intervals_pct,
                     lack_sigma_g=_lack_sigma_g(a))


def _lack_sigma_g(a: Analysis) -> float:
    """The largest sigma the engine file's lacks leave on the cumulative cold-hot excess over the phase, g."""
    if not a.scenarios or "chosen" not in a.scenarios:
        return 0.0
    totals = {n: np.sum([np.nan_to_num(v[k]) for k in KEYS if k in v], axis=0) for n, v in a.scenarios.items()}
    return float(weighted.lack_sigma(totals).max())


def outcome(a: Analysis, d: Derived, residual: ResidualResult | str, validation: dict[str, Any] | None = None
            ) -> Outcome:
    """The one Outcome: ``residual`` the loop's result, or why there is none."""
    result = residual if isinstance(residual, ResidualResult) else None
    error = None if result is not None else str(residual)
    return Outcome(analysis=a, derived=d, residual=result, residual_error=error,
                   loop_table=table.loop_table(a, d.table, result), validation=validation)
