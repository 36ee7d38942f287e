"""A joint fit of the residual loop's candidates on top of a model with its own errors (issue 22).

The greedy loop (loop.py) fits one candidate at a time to what the chosen model leaves. On an
engine whose structure differs from the model's, the model itself is 1-3 pt off, in slow shapes
(the coolant deficit, the oil's viscosity) that an alternator's recharge or a gearbox drag share,
so the greedy fit either rejects every candidate or hands their fuel to the wrong term.

Here the model is not one curve but what its data leave open: any convex mixture of the analysis'
scenarios (postproc/results/intervals.py, postproc/results/structural.py: the dyno's film readings with their own
i and UA, UA at the cycle's heat flow, the ECU torque holding the cold friction, ...), each the
whole cold-minus-hot excess of the paper's effects and the operating points. A model term can
therefore move only as far as a scenario its data allow, never further: that is the prior.
Candidates come on top with their physical bounds, which are constraints of the fit, not grounds
for rejection. Every subset of the candidates in play is fitted, and scored out of sample (five
folds of interleaved 10 s bins); a subset with one more effect must lower the held-out error by
at least ADD_BAR of what the smaller one leaves, so that an effect enters on evidence, not on
the freedom of one more column.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import lsq_linear

from postproc.results.analysis import Analysis
from postproc.results.intervals import KEYS
from postproc.residual.candidates import LIBRARY, Candidate, MissingSignal, PhasePair, converter
from postproc.residual.curve import measured_flows_g_s
from postproc.residual.fit import bin_grams, fold_of_bins
from postproc.residual.loop import candidate_signatures

EVIDENCE_PCT = 0.5  # pt a candidate moves the curve at its physical minimum: its own signals show it directly
ADD_BAR = 0.2  # between the gains absent (<= 0.00) and present (>= 0.37) candidates get on the simulator (seeds 1-3,
#                benchmarks/calibrate_joint_bar.py); never set on the external set, which only validates it
HELD_OFF_MIN_ROWS = 100  # 10 s of driving the hot phase locks at and the cold converter has not yet locked once
SUM_WEIGHT = 1e3  # the mixture's weights sum to one: a stiff row of the least squares


@dataclass(frozen=True)
class JointEffect:
    name: str
    coefficient: float
    share_pct: float


@dataclass
class JointResult:
    added: list[JointEffect]
    mixture: dict[str, float]  # scenario -> weight of the model's reading
    cv_error: dict[tuple[str, ...], float]  # subset -> held-out RMS, g per bin
    in_play: list[str]
    rms_before_pct: float
    rms_after_pct: float
    notes: list[str] = field(default_factory=list)
    shares_pct: dict[str, float] = field(default_factory=dict)  # each row under the fitted mixture of readings

    def summary(self) -> dict:
        return {"added_effects": [e.name for e in self.added],
                "effects": [{"name": e.name, "coefficient": round(e.coefficient, 5), "share_pct": round(e.share_pct, 4)}
                            for e in self.added],
                "mixture": {k: round(v, 4) for k, v in self.mixture.items() if v > 1e-3},
                "in_play": self.in_play, "rms_before_pct": round(self.rms_before_pct, 4),
                "rms_after_pct": round(self.rms_after_pct, 4),
                "shares_pct": {k: round(v, 4) for k, v in self.shares_pct.items()},
                "cv_error": {"+".join(k) or "(none)": round(v, 5) for k, v in self.cv_error.items()},
                "notes": self.notes}


def _scenario_rows_g_s(a: Analysis) -> dict[str, np.ndarray]:
    """Each scenario's cold-minus-hot excess (paper's effects + operating points), g/s per row."""
    out = {}
    for name, curves in a.scenarios.items():
        total = sum(np.nan_to_num(curves[k]) for k in KEYS)
        out[name] = np.diff(np.concatenate([[0.0], total])) / a.dt_s
    return out


def _solve(x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, n_mix: int) -> np.ndarray:
    row = np.zeros((1, x.shape[1]))
    row[0, :n_mix] = SUM_WEIGHT
    return lsq_linear(np.vstack([x, row]), np.concatenate([y, [SUM_WEIGHT]]), bounds=(low, high),
                      method="bvls").x


def _cv(x, y, low, high, n_mix) -> float:
    folds = fold_of_bins(y.size)
    err = []
    for k in np.unique(folds):
        test = folds == k
        c = _solve(x[~test], y[~test], low, high, n_mix)
        err.append((y[test] - x[test] @ c) ** 2)
    return float(np.sqrt(np.mean(np.concatenate(err))))


def joint_fit(a: Analysis, library: tuple[Candidate, ...] = LIBRARY, add_bar: float = ADD_BAR) -> JointResult:
    """Candidates and the model's own readings fitted together; every subset scored out of sample."""
    pair = PhasePair(a)
    cold, hot = measured_flows_g_s(a)
    y = bin_grams(np.nan_to_num(cold - hot), a.dt_s)
    scen = _scenario_rows_g_s(a)
    names = list(scen)
    mix = np.column_stack([bin_grams(scen[n], a.dt_s) for n in names])
    signatures, _ = candidate_signatures(pair, a.bags.hot_g, library)
    by_name = {c.name: c for c in library}
    cols = {n: bin_grams(s, a.dt_s) for n, s in signatures.items()}
    in_play = list(cols)
    n_mix = len(names)
    # Direct evidence: a candidate whose physics has a least coefficient (an alternator's 1/eta_alt >= 1/0.8)
    # and whose signals at that least coefficient already move the curve is in the data, whatever the shape says.
    forced = tuple(n for n in in_play if by_name[n].bounds[0] > 0
                   and by_name[n].bounds[0] * cols[n].sum() / a.bags.hot_g * 100.0 >= EVIDENCE_PCT)
    notes = [f"{n}: its own signals show it (at its least physical coefficient it moves the curve by "
             f"{by_name[n].bounds[0] * cols[n].sum() / a.bags.hot_g * 100.0:.2f} pt): in every subset" for n in forced]

    def design(subset: tuple[str, ...]):
        x = np.column_stack([mix] + [cols[n][:, None] for n in subset]) if subset else mix
        low = np.concatenate([np.zeros(n_mix), [by_name[n].bounds[0] if n in forced else min(by_name[n].bounds[0], 0.0)
                                                for n in subset]])
        high = np.concatenate([np.ones(n_mix), [by_name[n].bounds[1] for n in subset]])
        return x, low, high

    cv = {}
    for size in range(len(in_play) + 1):
        for subset in itertools.combinations(in_play, size):
            if set(forced) <= set(subset):
                cv[subset] = _cv(*design(subset)[:1], y, *design(subset)[1:], n_mix)
    chosen: tuple[str, ...] = forced
    while True:  # grow from the empty set: the best superset by one, if it clears the bar
        bigger = [s for s in cv if len(s) == len(chosen) + 1 and set(chosen) <= set(s)]
        if not bigger:
            break
        best = min(bigger, key=cv.get)
        if cv[best] > (1.0 - add_bar) * cv[chosen]:
            break
        chosen = best
    x, low, high = design(chosen)
    c = _solve(x, y, low, high, n_mix)
    hot_g = a.bags.hot_g
    added = [JointEffect(n, float(c[n_mix + j]), float(c[n_mix + j] * cols[n].sum() / hot_g * 100.0))
             for j, n in enumerate(chosen)]
    cum = lambda v: np.cumsum(v) / hot_g * 100.0  # noqa: E731
    before = cum(y - mix[:, names.index("chosen")])
    after = cum(y - x @ c)
    weights = dict(zip(names, c[:n_mix].tolist()))
    shares = {k: float(sum(w * np.nan_to_num(a.scenarios[n][k])[-1] for n, w in weights.items()) / hot_g * 100.0)
              for k in KEYS}
    held = _held_off_lockup(a, pair)
    if held is not None:
        added = [e for e in added if e.name != held[0].name] + [held[0]]
        notes.append(held[1])
    return JointResult(added, weights, cv, in_play, float(np.sqrt(np.mean(before ** 2))),
                       float(np.sqrt(np.mean(after ** 2))), notes, shares)


def _held_off_lockup(a: Analysis, pair: PhasePair) -> tuple[JointEffect, str] | None:
    """A lock-up held off is shown by TCU_TccState itself, not by the residual's shape: its fuel is already in
    the operating-points row (the cold phase runs at the open converter's speed and torque), so no fit can
    find it beside that row. Named when the cold converter stays open from the start through at least
    HELD_OFF_MIN_ROWS rows the hot phase locks at; its share is the operating-points row on those rows."""
    try:
        rows = converter.held_off_rows(pair)
    except MissingSignal:
        return None
    if rows.sum() < HELD_OFF_MIN_ROWS or a.model.operating_points_g_s is None:
        return None
    share = float(a.model.operating_points_g_s[rows].sum() * a.dt_s / a.bags.hot_g * 100.0)
    return (JointEffect(converter.CANDIDATE.name, 1.0, share),
            f"{converter.CANDIDATE.name}: TCU_TccState shows it (the cold converter open from the start through "
            f"{rows.sum() * a.dt_s:.0f} s the hot phase drives locked): {share:+.2f} pt, "
            "inside the operating-points row")


def print_joint(r: JointResult) -> None:
    """The joint fit's findings, a few lines."""
    found = ", ".join(f"{e.name} {e.share_pct:+.2f} pt" for e in r.added) or "nothing"
    print(f"joint fit (candidates with the model's open readings): added {found}; "
          f"RMS {r.rms_before_pct:.2f} -> {r.rms_after_pct:.2f} pt")
    print("  shares under that reading: " + ", ".join(f"{k} {v:+.2f}" for k, v in r.shares_pct.items()) + " pt")
    top = sorted(r.mixture.items(), key=lambda kv: -kv[1])[:3]
    print("  the model's reading: " + ", ".join(f"{k} {v:.2f}" for k, v in top if v > 1e-3))
    for note in r.notes:
        print(f"  {note}")
