"""The residual loop's fit: the candidates and the model's own open readings, fitted jointly (issue 22).

A fit of one candidate at a time to what the chosen model leaves fails on an engine whose structure
differs from the model's: the model itself is 1-3 pt off, in slow shapes (the coolant deficit, the
oil's viscosity) that an alternator's recharge or a gearbox drag share, so a lone candidate either
lands on a bound or takes the model's error for an effect.

Here the model is not one curve but what its data leave open: any convex mixture of the analysis'
scenarios (postproc/results/intervals.py, postproc/results/structural.py: the dyno's film readings
with their own i and UA, UA at the cycle's heat flow, the ECU torque holding the cold friction, ...),
each the whole cold-minus-hot excess of the paper's effects and the operating points. A model term
can therefore move only as far as a scenario its data allow, never further: that is its prior.
Candidates come on top with their physical bounds, which are constraints of the fit, not grounds for
rejection. Every subset of the candidates in play is fitted and scored out of sample (five folds of
interleaved 10 s bins); one more effect enters only if it lowers the held-out error by at least the
add bar (thresholds.ADD_BAR) of what the smaller set leaves.

Direct evidence: a candidate whose own signals show its fuel whatever the residual's shape (V x I for
the alternator, lambda for the enrichment) has a least physical coefficient (Candidate.evidence_bounds);
where its signals at that least coefficient move the curve by EVIDENCE_PCT, it is in every subset
and its coefficient is held to that range.
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass

import numpy as np

from postproc.models.cold_phase import EFFECTS
from postproc.residual.candidates import Candidate
from postproc.residual.curve import measured_flows_g_s
from postproc.residual.bins import JACKKNIFE_BLOCKS, bin_grams, fold_of_bins
from postproc.residual.bounded_lstsq import bounded_lstsq
from postproc.residual.facts import LoopFacts

# Each scenario's curves (results/intervals.py's scenario_curves): the paper's effects and the operating points.
# Named here, not imported from results: results holds the loop's result, so the loop imports nothing of it.
KEYS = (*EFFECTS, "operating_points")

EVIDENCE_PCT = 0.5  # pt a candidate moves the curve at its least physical coefficient: its own signals show it
SUM_WEIGHT = 1e3  # the mixture's weights sum to one: a stiff row of the least squares
CHOSEN = "chosen"  # the scenario Table 1 shows


@dataclass(frozen=True)
class JointFit:
    chosen: tuple[str, ...]  # the candidates in, in library order
    coefficients: dict[str, float]
    sigma: dict[str, float]  # block jackknife combined with the move from the model's own reading
    weights: dict[str, float]  # scenario -> weight of the model's reading
    gains: dict[str, float]  # in play -> share of the held-out error it removes (against the set without it)
    forced: tuple[str, ...]
    evidence_pct: dict[str, float]  # forced -> pt its signals show at its least physical coefficient
    cv_error: dict[tuple[str, ...], float]  # every subset -> held-out RMS, g per bin
    design: Design | None = None  # the binned columns, for the profile of a coefficient (residual/separable.py)
    profiled: tuple[str, ...] = ()  # in because the bins reject its absence, though it gains less than the bar


def scenario_rows_g_s(a: LoopFacts) -> dict[str, np.ndarray]:
    """Each scenario's cold-minus-hot excess (paper's effects + operating points), g/s per row."""
    out = {}
    for name, curves in a.scenarios.items():
        total = sum(np.nan_to_num(curves[k]) for k in KEYS)
        out[name] = np.diff(np.concatenate([[0.0], total])) / a.dt_s
    return out


def reading_shares_pct(a: LoopFacts, weights: dict[str, float]) -> dict[str, float]:
    """Each row of Table 1 under a mixture of the model's readings, points of the hot bag."""
    return {k: float(sum(w * np.nan_to_num(a.scenarios[n][k][-1]) for n, w in weights.items()) / a.bags.hot_g * 100.0)
            for k in KEYS}


def solve(x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, n_mix: int) -> np.ndarray:
    row = np.zeros((1, x.shape[1]))
    row[0, :n_mix] = SUM_WEIGHT
    return bounded_lstsq(np.vstack([x, row]), np.concatenate([y, [SUM_WEIGHT]]), low, high)


def _cv(x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, n_mix: int) -> float:
    folds = fold_of_bins(y.size)
    err = []
    for k in np.unique(folds):
        test = folds == k
        err.append((y[test] - x[test] @ solve(x[~test], y[~test], low, high, n_mix)) ** 2)
    return float(np.sqrt(np.mean(np.concatenate(err))))


def _jackknife(x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, n_mix: int) -> np.ndarray:
    blocks = np.arange(y.size) * JACKKNIFE_BLOCKS // y.size
    leave_out = np.array([solve(x[blocks != b], y[blocks != b], low, high, n_mix) for b in range(JACKKNIFE_BLOCKS)])
    n = JACKKNIFE_BLOCKS
    return np.sqrt((n - 1) / n * np.sum((leave_out - leave_out.mean(axis=0)) ** 2, axis=0))


class Design:
    """The binned columns: the model's readings, then the candidates of a subset with their bounds."""

    def __init__(self, a: LoopFacts, signatures: dict[str, np.ndarray], by_name: dict[str, Candidate]) -> None:
        cold, hot = measured_flows_g_s(a)
        self.y = bin_grams(np.nan_to_num(cold - hot), a.dt_s)
        scenarios = scenario_rows_g_s(a)
        self.names = list(scenarios)
        self.mix = np.column_stack([bin_grams(scenarios[n], a.dt_s) for n in self.names])
        self.cols = {n: bin_grams(s, a.dt_s) for n, s in signatures.items()}
        self.by_name = by_name
        self.extra_bounds: dict[str, tuple[float, float]] = {}
        self.pct_per_unit = {n: float(c.sum()) / a.bags.hot_g * 100.0 for n, c in self.cols.items()}
        self.evidence = {}
        for n in self.cols:
            evidence_bounds = by_name[n].evidence_bounds
            least = evidence_bounds[0] if evidence_bounds else 0.0
            if least > 0 and least * self.pct_per_unit[n] >= EVIDENCE_PCT:
                self.evidence[n] = least * self.pct_per_unit[n]

    def with_column(self, name: str, column: np.ndarray, bounds: tuple[float, float], hot_bag_g: float) -> Design:
        """A copy with one more column that is no candidate (residual/window.py's probe), with its own bounds."""
        d = copy.copy(self)
        d.cols = self.cols | {name: column}
        d.pct_per_unit = self.pct_per_unit | {name: float(column.sum()) / hot_bag_g * 100.0}
        d.extra_bounds = self.extra_bounds | {name: bounds}
        return d

    def bounds_of(self, name: str) -> tuple[float, float]:
        if name in self.extra_bounds:
            return self.extra_bounds[name]
        c = self.by_name[name]
        if name in self.evidence and c.evidence_bounds is not None:  # in evidence only with its bounds
            return c.evidence_bounds
        return min(c.bounds[0], 0.0), c.bounds[1]

    def __call__(self, subset: tuple[str, ...], free_model: bool = True):
        n_mix = len(self.names)
        x = np.column_stack([self.mix] + [self.cols[n][:, None] for n in subset])
        low = np.concatenate([np.zeros(n_mix), [self.bounds_of(n)[0] for n in subset]])
        high = np.concatenate([np.ones(n_mix), [self.bounds_of(n)[1] for n in subset]])
        if not free_model:  # the model held at Table 1's reading, within 1e-9
            high[:n_mix] = 1e-9
            low[self.names.index(CHOSEN)], high[self.names.index(CHOSEN)] = 1.0 - 1e-9, 1.0
        return x, self.y, low, high, n_mix


def joint_fit(a: LoopFacts, signatures: dict[str, np.ndarray], by_name: dict[str, Candidate],
              add_bar: float, profiled: tuple[str, ...] = ()) -> JointFit:
    """Candidates and the model's own readings fitted together; every subset scored out of sample. ``profiled``:
    candidates whose absence the bins reject (residual/separable.py), in from the start beside the forced ones."""
    d = Design(a, signatures, by_name)
    in_play = tuple(signatures)
    forced = tuple(n for n in in_play if n in d.evidence)
    cv = {s: _cv(*d(s)) for k in range(len(in_play) + 1) for s in itertools.combinations(in_play, k)}
    chosen = tuple(n for n in in_play if n in forced or n in profiled)
    while True:  # grow from the forced set: the best superset by one, if it clears the bar
        bigger = [s for s in cv if len(s) == len(chosen) + 1 and set(chosen) <= set(s)]
        if not bigger or cv[min(bigger, key=cv.__getitem__)] > (1.0 - add_bar) * cv[chosen]:
            break
        chosen = min(bigger, key=cv.__getitem__)
    gains = {}
    for n in in_play:
        with_n = tuple(m for m in in_play if m in chosen or m == n)
        without = tuple(m for m in with_n if m != n)
        gains[n] = 1.0 - cv[with_n] / cv[without] if cv[without] > 0 else 0.0
    c = solve(*d(chosen))
    n_mix = len(d.names)
    sigma = np.hypot(_jackknife(*d(chosen)), c - solve(*d(chosen, free_model=False)))
    return JointFit(chosen, {n: float(c[n_mix + j]) for j, n in enumerate(chosen)},
                    {n: float(sigma[n_mix + j]) for j, n in enumerate(chosen)},
                    dict(zip(d.names, c[:n_mix].tolist())), gains, forced, d.evidence, cv, d,
                    tuple(n for n in profiled if n in chosen))
