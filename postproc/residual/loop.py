"""``close_loop()``: residual -> candidates' signatures -> forward selection -> the model re-run with them.

Every candidate whose signals are recorded and whose signature could matter at all
(at its upper bound it would move the curve by at least MIN_SIGNAL_PCT) competes; the
drivers' own differences are taken out of the scored bins; the selection adds what
earns its place out of sample; the chosen coefficients are fitted to the cumulative
measured curve; what is left is described when it exceeds the tolerances.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from postproc.residual.candidates import LIBRARY, Candidate, MissingSignal, PhasePair
from postproc.residual.curve import Residual, residual_of
from postproc.residual.drive import drive_shift_g_s
from postproc.residual.fit import bin_grams, fit_curve
from postproc.residual.result import AddedEffect, CandidateOutcome, ResidualResult
from postproc.residual.select import Step, forward_select
from postproc.residual.shape import describe
from postproc.residual.thresholds import MAX_FINAL_PCT, MAX_RMS_PCT, MIN_GAIN
from postproc.results.analysis import Analysis

MIN_SIGNAL_PCT = 0.1  # points of the hot bag: a signature that cannot move the curve by this is not in play


def candidate_signatures(pair: PhasePair, hot_bag_g: float, library: tuple[Candidate, ...]
                ) -> tuple[dict[str, np.ndarray], list[CandidateOutcome]]:
    signatures, outcomes = {}, []
    for c in library:
        try:
            s = c.signature(pair)
        except MissingSignal as missing:
            outcomes.append(CandidateOutcome(c, "not recorded", f"{missing} is not in the recording"))
            continue
        reach_pct = c.bounds[1] * float(np.abs(s).sum() * pair.dt_s) / hot_bag_g * 100.0
        if reach_pct < MIN_SIGNAL_PCT:
            outcomes.append(CandidateOutcome(c, "no signal", f"its signals show nothing in this run: at its bound "
                                                             f"it would move the curve by {reach_pct:.3f} pt"))
            continue
        signatures[c.name] = s
    return signatures, outcomes


def _why_not(name: str, steps: list[Step], min_gain: float) -> str:
    tried = [s for s in steps if s.name == name]
    last = tried[-1]
    if last.at_bound:
        return (f"the fit pushes its coefficient onto a physical bound (step {last.step}): the residual's shape is "
                "not this effect's")
    return f"lowers the out-of-sample error by only {last.gain * 100:.0f} % (needs {min_gain * 100:.0f} %)"


def _fitted(residual: Residual, chosen: list[Candidate], signatures: dict[str, np.ndarray],
            binned: np.ndarray) -> tuple[list[AddedEffect], list[str]]:
    """The chosen effects' coefficients fitted to the cumulative measured curve, and the names of those
    the fit pushes onto a physical bound (they are not those effects).

    Their uncertainty adds to the jackknife's the difference from the coefficients the
    scored 10 s bins gave (``binned``): the two weigh the residual's slow part
    differently, and its slow part is where the paper's model has errors of its own
    (eq. 10's coolant lags the walls) and the bags theirs, which no block jackknife sees.
    """
    if not chosen:
        return [], []
    x = np.column_stack([residual.cumulative_pct(signatures[c.name]) for c in chosen])
    low, high = np.array([c.bounds[0] for c in chosen]), np.array([c.bounds[1] for c in chosen])
    curve = fit_curve(x, residual.cumulative_pct(), low, high)
    sigma = np.hypot(curve.sigma, curve.coefficients - binned)
    added = [AddedEffect(c, float(k), float(s), k * signatures[c.name], float(k * x[-1, i]), float(s * abs(x[-1, i])))
             for i, (c, k, s) in enumerate(zip(chosen, curve.coefficients, sigma))]
    return added, [c.name for c, bound in zip(chosen, curve.at_bound) if bound]


def close_loop(a: Analysis, min_gain: float = MIN_GAIN, max_rms_pct: float = MAX_RMS_PCT,
               max_final_pct: float = MAX_FINAL_PCT, library: tuple[Candidate, ...] = LIBRARY) -> ResidualResult:
    """Find, explain and close the residual of one analysed run."""
    residual = residual_of(a)
    pair = PhasePair(a)
    drive = drive_shift_g_s(pair)
    signatures, outcomes = candidate_signatures(pair, a.bags.hot_g, library)
    by_name = {c.name: c for c in library}
    columns = {n: bin_grams(s, a.dt_s) for n, s in signatures.items()}
    y = bin_grams(residual.flow_g_s - drive, a.dt_s)
    pinned: list[str] = []  # chosen, but the curve fit pushes them onto a bound: select again without them
    while True:
        free = {n: x for n, x in columns.items() if n not in pinned}
        selection = forward_select(free, {n: by_name[n].bounds for n in free}, y, min_gain)
        added, at_bound = _fitted(residual, [by_name[n] for n in selection.chosen], signatures,
                                  selection.score.coefficients)
        if not at_bound:
            break
        pinned += at_bound
    for name in signatures:
        if name in selection.chosen:
            reason = f"added at step {selection.chosen.index(name) + 1}"
            outcomes.append(CandidateOutcome(by_name[name], "added", reason))
        elif name in pinned:
            outcomes.append(CandidateOutcome(by_name[name], "not added", "chosen, but fitted to the measured curve "
                                             "its coefficient lands on a physical bound: not this effect"))
        else:
            outcomes.append(CandidateOutcome(by_name[name], "not added", _why_not(name, selection.steps, min_gain)))
    order = {c.name: i for i, c in enumerate(library)}
    outcomes.sort(key=lambda o: order[o.candidate.name])
    result = ResidualResult(residual, drive, added, outcomes, selection.steps, min_gain, max_rms_pct, max_final_pct)
    return replace(result, shape=describe(a, result)) if result.unexplained else result
