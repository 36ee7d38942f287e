"""Each effect's share of the cold-phase excess and what hangs on it: pure functions of an ``Analysis``.

Shares are in % of the hot bag (the unit of the paper's Table 1); the closure, the joint
shares and the intervals are computed from them and the scenarios, and returned, never kept.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from postproc.models.cold_phase import EFFECTS
from postproc.pipeline.measured import measured_increase_curve_pct
from postproc.results import structural, weighted
from postproc.results.analysis import Analysis
from postproc.results.closure import LARGE_FACTOR, Closure, bag_closing_ua
from postproc.results.intervals import BAGS, KEYS, RESOLUTION, share_intervals, shares_at


def effect_g(a: Analysis) -> dict[str, float]:
    return {e: float(a.model.effect_g_s[e].sum() * a.dt_s) for e in EFFECTS}


def shares_pct(a: Analysis) -> dict[str, float]:
    """Each effect's additive share of the cold-phase excess, % of the hot bag, plus totals."""
    shares = {e: g / a.bags.hot_g * 100.0 for e, g in effect_g(a).items()}
    shares["model_total"] = sum(shares[e] for e in EFFECTS)
    shares["measured"] = (a.bags.cold_g / a.bags.hot_g - 1.0) * 100.0
    if a.model.operating_points_g_s is not None:  # beyond the paper: its own row, not in model_total
        shares["operating_points"] = float(a.model.operating_points_g_s.sum()) * a.dt_s / a.bags.hot_g * 100.0
    return shares


def closure(a: Analysis, shares: dict[str, float]) -> Closure:
    """The paper's bag-closing UA, bounded (results/closure.py): a check on the split, not a result."""
    ua = a.model.ua_w_per_k
    per_ua = shares["engine_hardware"] / ua if ua > 0 else 0.0
    return bag_closing_ua(shares, per_ua, ua)


def joint_pct(a: Analysis, intervals_pct: dict[str, tuple[float, float]]) -> dict[str, dict]:
    """Effects the data cannot separate, with their sum and its interval (results/structural.py)."""
    return structural.joint(shares_at(a.scenarios, -1, a.bags.hot_g), scenario_weights(a),
                            intervals_pct) if a.scenarios else {}


def scenario_weights(a: Analysis) -> weighted.Weights:
    """Each reading's weight and each measured input's posterior on the run's measured curve (results/weighted.py),
    alike without one."""
    totals = {name: np.sum([v[k] for k in KEYS if k in v], axis=0) / a.bags.hot_g * 100.0
              for name, v in a.scenarios.items()}
    measured_inputs = tuple(g for g in weighted.POSTERIOR_NOISE if g != "i=" or a.engine.provenance.i_sigma_measured)
    return weighted.curve_weights(totals, measured_curve_pct(a), measured_inputs)


def closing_estimate(c: Closure) -> float | None:
    """The hardware term that closes the bags, where the closure is an estimate of it: within its bounds and
    not so large that an effect the model lacks is being booked as wall heat (results/closure.py)."""
    if c.bound is not None or not np.isfinite(c.unbounded_ua_w_per_k) \
            or c.unbounded_ua_w_per_k > LARGE_FACTOR * c.engine_file_ua_w_per_k:
        return None
    return max(c.gap_pct, 0.0)


def intervals_at(a: Analysis, row: int, hot_g: float, *, level: float = 0.95, leave_out: str | None = None,
                 closing: tuple[float, float] | None = None) -> dict[str, tuple[float, float]]:
    """The intervals over the phase up to the end of ``row``, % of ``hot_g`` (the hot fuel over that stretch)."""
    if not a.scenarios:
        return {}
    return share_intervals(shares_at(a.scenarios, row, hot_g), scenario_weights(a), _sampling_pt(a, row, hot_g),
                           level=level, leave_out=leave_out, closing=closing)


def _sampling_pt(a: Analysis, row: int, hot_g: float) -> dict[str, float]:
    """The operating points' least half-width from the 100 ms rows (intervals.sampling_halfwidth_g), pt."""
    return {} if a.sampling_g is None else {"operating_points": float(a.sampling_g[row] / hot_g * 100.0)}


def interval_levels(a: Analysis, closing: tuple[float, float] | None) -> dict[str, dict[str, tuple[float, float]]]:
    """The whole phase's intervals at every nominal level of weighted.LEVELS ("50", "80", "95" %)."""
    return {f"{level * 100:.0f}": intervals_at(a, -1, a.bags.hot_g, level=level, closing=closing)
            for level in weighted.LEVELS}


def lack_costs(a: Analysis, intervals_pct: dict[str, tuple[float, float]],
               closing: tuple[float, float] | None) -> dict[str, dict[str, float]]:
    """What the engine file lacks -> each share's 95 % interval width it costs, pt (with it less without it)."""
    lacks = sorted({k for name in a.scenarios if (k := weighted.kind(name)) in weighted.LACKS})
    costs = term_costs(a, intervals_pct, closing, lacks)
    return {weighted.LACKS[lack]: {k: v for k, v in costs[lack].items() if abs(v) >= 0.005} for lack in lacks}


def open_costs(a: Analysis, intervals_pct: dict[str, tuple[float, float]],
               closing: tuple[float, float] | None) -> list[dict[str, Any]]:
    """What the data leave open (each group of readings, weighted.READING_GROUPS), the pt of each share's 95 %
    interval width it costs (with it less without it: what knowing it would narrow) and what would settle it;
    the costliest first. A group whose readings, left out, would not narrow a share (the others then weigh
    more) costs that share nothing, and a group that narrows none is not listed."""
    groups = [g for g in weighted.READING_GROUPS if any(g in weighted.reading_groups(n) for n in a.scenarios
                                                        if weighted.kind(n) == "reading")]
    costs = term_costs(a, intervals_pct, closing, groups)
    rows = [{"open": weighted.READING_GROUPS[g][0], "settled_by": weighted.READING_GROUPS[g][1],
             "width_pt": {k: v for k, v in costs[g].items() if v >= 0.005}} for g in groups]
    return sorted((r for r in rows if r["width_pt"]), key=lambda r: -max(r["width_pt"].values()))


def term_costs(a: Analysis, intervals_pct: dict[str, tuple[float, float]], closing: tuple[float, float] | None,
               terms: list[str] | None = None) -> dict[str, dict[str, float]]:
    """Each term of the intervals (weighted.terms, the resolution floor, the bags) -> each share's 95 % width it
    costs, pt: the width with it less the width without it. The terms add in quadrature, so the costs sum to
    less than the width; what a term costs is what leaving it out would narrow."""
    if terms is None:
        terms = [*weighted.terms(list(a.scenarios)), RESOLUTION, *([BAGS] if a.scenarios else [])]
    if not a.scenarios:
        return {term: {} for term in terms}
    out: dict[str, dict[str, float]] = {}
    at_end, weights, sampling = shares_at(a.scenarios, -1, a.bags.hot_g), scenario_weights(a), \
        _sampling_pt(a, -1, a.bags.hot_g)  # the same for every term: computed once
    for term in terms:
        without = share_intervals(at_end, weights, sampling, leave_out=term, closing=closing)
        out[term] = {k: round((hi - lo) - (without[k][1] - without[k][0]), 4) for k, (lo, hi) in intervals_pct.items()}
    return out


def flows(a: Analysis) -> pd.DataFrame:
    """Fuel flows per row, g/s: the adjusted hot simulation, each effect's step, the ECU's."""
    table = {"time_in_phase_s": a.cold["time_in_phase_s"].to_numpy(), "hot_simulation_g_s": a.model.hot_g_s}
    table |= {f"{e}_g_s": a.model.effect_g_s[e] for e in EFFECTS}
    table["model_cold_g_s"] = a.model.hot_g_s + sum(a.model.effect_g_s[e] for e in EFFECTS)
    if a.cold_ecu is not None and a.hot_ecu is not None:
        table["ecu_cold_g_s"], table["ecu_hot_g_s"] = a.cold_ecu.ecu_g_s, a.hot_ecu.ecu_g_s
    return pd.DataFrame(table)


def measured_curve_pct(a: Analysis) -> np.ndarray | None:
    if a.cold_ecu is None or a.hot_ecu is None:
        return None
    return measured_increase_curve_pct(a.cold_ecu, a.hot_ecu, a.bags.cold_g, a.bags.hot_g, a.dt_s)


def curves(a: Analysis) -> pd.DataFrame:
    """Cumulative increase over time in phase per effect, their sum and the measured curve,
    % of the hot bag (the paper's Fig. 7): each ends at its share."""
    table = {"time_in_phase_s": a.cold["time_in_phase_s"].to_numpy() + a.dt_s,
             "cold_distance_km": a.cold["distance_km"].to_numpy()}
    for e in EFFECTS:
        table[e] = np.cumsum(a.model.effect_g_s[e]) * a.dt_s / a.bags.hot_g * 100.0
    table["model_total"] = sum(table[e] for e in EFFECTS)
    measured = measured_curve_pct(a)
    if measured is not None:
        table["measured"] = measured
    return pd.DataFrame(table)
