"""Table 1 over the first d km and per phase of the cycle: pure functions of an ``Analysis``.

Each share over a stretch is in % of the hot test's fuel over the same stretch, and every
scenario is evaluated over that stretch (intervals.py), not the phase's interval scaled.
"""

from __future__ import annotations

import numpy as np

from postproc import names
from postproc.models.cold_phase import EFFECTS
from postproc.results.analysis import DISTANCES_KM, FURTHER_EVERY_KM, NEAR_KM, Analysis
from postproc.results.intervals import share_intervals
from postproc.results.shares import intervals_at, measured_curve_pct, scenario_weights


def phase_ends(a: Analysis) -> tuple[tuple[str, int, int], ...]:
    """Each analysed phase of the cycle: its label and its rows [first, end) in the cold test's table."""
    n = len(a.cold)
    return tuple((p.label, min(lo, n), min(hi, n)) for p, lo, hi in a.cycle.phase_rows(a.dt_s))


def phase_ends_km(a: Analysis) -> tuple[tuple[str, float], ...]:
    """Each analysed phase's label and the cold test's distance at its end, km to the metre."""
    distance = a.cold["distance_km"].to_numpy()
    return tuple((label, float(round(distance[max(b - 1, 0)], 3))) for label, _, b in phase_ends(a))


def coolant_start_degc(a: Analysis) -> float | None:
    """The cold phase's first coolant reading: how cold the start was."""
    coolant = a.cold[names.COOLANT].dropna()
    return float(coolant.iloc[0]) if coolant.size else None


def distance_ends(a: Analysis) -> tuple[tuple[float, str], ...]:
    """Where per_distance stops: 1..5 km, every 5 km beyond, each phase's end (km, label; "" for a round km)."""
    distance = a.cold["distance_km"].to_numpy()
    end_km = float(distance[-1])
    ends = {km: f"end of {label}" for label, km in phase_ends_km(a)}
    ends[end_km] = ends.pop(float(round(end_km, 3)), "end")
    further = np.arange(2 * FURTHER_EVERY_KM, end_km, FURTHER_EVERY_KM)
    rounds = [float(d) for d in (*DISTANCES_KM, *further)
              if d < end_km and all(abs(d - e) > NEAR_KM for e in ends)]
    return tuple(sorted([(d, "") for d in rounds] + list(ends.items())))


def _stretch_entry(a: Analysis, row: int, hot_g: float, d: float) -> dict[str, float]:
    entry = {"distance_km": round(d, 3), "time_in_phase_s": float((row + 1) * a.dt_s)}
    for e in EFFECTS:
        entry[f"{e}_pct"] = float(np.sum(a.model.effect_g_s[e][:row + 1]) * a.dt_s / hot_g * 100.0)
    entry["total_pct"] = sum(entry[f"{e}_pct"] for e in EFFECTS)
    return entry


def per_distance(a: Analysis, ends: tuple[tuple[float, str], ...], closes: bool) -> tuple[dict[str, float], ...]:
    """Each effect's excess over the first d km of the cold test, % of the hot test's fuel over the
    same stretch (the adjusted hot simulation), at the distances ``ends`` names; ``closes``: the bags'
    closure is an estimate of the hardware term (shares.closing_estimate), so is the measured curve's."""
    distance = a.cold["distance_km"].to_numpy()
    hot_cum_g = np.cumsum(a.model.hot_g_s) * a.dt_s
    measured = measured_curve_pct(a)
    op = a.model.operating_points_g_s
    out = []
    for d, _ in ends:
        row = min(int(np.searchsorted(distance, d - 1e-9)), distance.size - 1)
        hot_g = hot_cum_g[row]
        entry = _stretch_entry(a, row, hot_g, d)
        closing = None
        if measured is not None:
            entry["measured_pct"] = float(measured[row] * a.bags.hot_g / hot_g)
            if op is not None and closes:  # the hardware term closing the model on the measured curve so far
                others = entry["total_pct"] - entry["engine_hardware_pct"] + float(
                    np.sum(op[:row + 1]) * a.dt_s / hot_g * 100.0)
                closing = (max(entry["measured_pct"] - others, 0.0), entry["measured_pct"])
        for e, (lo, hi) in intervals_at(a, row, hot_g, closing=closing).items():
            if e in EFFECTS:
                entry[f"{e}_lo_pct"], entry[f"{e}_hi_pct"] = lo, hi
        out.append(entry)
    return tuple(out)


def per_phase(a: Analysis) -> tuple[dict[str, float | str], ...]:
    """Table 1 per phase of the cycle: each analysed phase's bags, its measured increase and each
    effect's share of it with its interval, % of that phase's hot bag (where the cold penalty sits)."""
    out = []
    ends = phase_ends(a)
    single = len(ends) == 1
    distance = a.cold["distance_km"].to_numpy()
    for (label, lo, hi), phase in zip(ends, a.cycle.analysed):
        cold_g = a.bags.cold_g if single else a.bags.cold_phases_g[phase.name]
        hot_g = a.bags.hot_g if single else a.bags.hot_phases_g[phase.name]
        entry: dict[str, float | str] = {
            "phase": label, "start_s": lo * a.dt_s, "end_s": hi * a.dt_s,
            "distance_km": float(distance[hi - 1] - (distance[lo - 1] if lo else 0.0)),
            "cold_bag_g": cold_g, "hot_bag_g": hot_g, "measured_pct": (cold_g / hot_g - 1.0) * 100.0}
        for e in EFFECTS:
            entry[f"{e}_pct"] = float(a.model.effect_g_s[e][lo:hi].sum() * a.dt_s / hot_g * 100.0)
        entry["total_pct"] = sum(float(entry[f"{e}_pct"]) for e in EFFECTS)
        for e, (s_lo, s_hi) in _intervals_between(a, (lo, hi), hot_g).items():
            if e in EFFECTS:
                entry[f"{e}_lo_pct"], entry[f"{e}_hi_pct"] = s_lo, s_hi
        out.append(entry)
    return tuple(out)


def _intervals_between(a: Analysis, rows: tuple[int, int], hot_g: float) -> dict[str, tuple[float, float]]:
    """The intervals over rows [first, end) of the cold test, % of ``hot_g`` (every scenario over that stretch)."""
    if not a.scenarios:
        return {}
    lo, hi = rows
    stretch = {name: {k: float((v[hi - 1] - (v[lo - 1] if lo else 0.0)) / hot_g * 100.0) for k, v in curves.items()}
               for name, curves in a.scenarios.items()}
    sampling = {} if a.sampling_g is None else {"operating_points": float(a.sampling_g[hi - 1] / hot_g * 100.0)}
    return share_intervals(stretch, scenario_weights(a), sampling)
