"""``close_loop()``: residual -> candidates' signatures -> the joint fit -> the model re-read with them.

Every candidate whose signals are recorded and whose signature could matter at all (at its
upper bound it would move the curve by at least MIN_SIGNAL_PCT) competes; the joint fit
(``joint``) fits them with the model's own open readings and lets in what earns its place out
of sample; a lock-up held off is named from TCU_TccState itself (``held_off``); what is left is
described when it exceeds the tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from postproc.residual.candidates import LIBRARY, Candidate, MissingSignal, PhasePair
from postproc.residual.curve import operating_points_g_s, residual_of
from postproc.residual.held_off import held_off_lockup
from postproc.residual.lookalike import WindowShape, outside_window, window_shape
from postproc.residual.joint import CHOSEN, JointFit, joint_fit, reading_shares_pct, scenario_rows_g_s
from postproc.residual.result import AddedEffect, CandidateOutcome, ResidualResult
from postproc.residual.separable import Separability, held_by_lacks, profile
from postproc.residual.shape import describe, moved_spans
from postproc.residual.facts import LoopFacts
from postproc.residual.thresholds import LoopOptions
from postproc.residual.window import PROBE, fit_with_probe, window_test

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


def _outcome(c: Candidate, fit: JointFit, add_bar: float) -> CandidateOutcome:
    gain = fit.gains[c.name]
    if c.name in fit.forced:
        return CandidateOutcome(c, "added", f"its own signals show it: at its least physical coefficient it moves "
                                            f"the curve by {fit.evidence_pct[c.name]:.2f} pt (in every subset)")
    if c.name in fit.profiled:
        return CandidateOutcome(c, "added", f"the bins reject its absence (held at its lower bound, their squared "
                                            f"error rises beyond chi-square 95 %), though it removes only "
                                            f"{gain * 100:.0f} % of the held-out error (the bar {add_bar * 100:.0f} %)")
    if c.name in fit.chosen:
        return CandidateOutcome(c, "added", f"removes {gain * 100:.0f} % of the held-out error the others leave "
                                            f"(needs {add_bar * 100:.0f} %)")
    return CandidateOutcome(c, "not added", f"removes only {gain * 100:.0f} % of the held-out error the chosen set "
                                            f"leaves (needs {add_bar * 100:.0f} %), fitted with the model's readings")


def _reading_move_g_s(a: LoopFacts, weights: dict[str, float]) -> np.ndarray:
    """The joint fit's reading of the model minus Table 1's central one (both with their operating points), per row."""
    rows = scenario_rows_g_s(a)
    return sum(w * rows[n] for n, w in weights.items()) - rows[CHOSEN]


def _model_shift_g_s(a: LoopFacts, weights: dict[str, float]) -> np.ndarray:
    """The joint fit's reading of the model (with its operating-points row) minus the paper's rows, per row."""
    return _reading_move_g_s(a, weights) + operating_points_g_s(a)


def _effect(a: LoopFacts, c: Candidate, signature: np.ndarray, fit: JointFit) -> AddedEffect:
    """A chosen candidate: its fitted flow on top of the model, and for a shift of the operating points the part
    Table 1's operating-points row already holds on its rows (its coefficient then the whole scale on the shift)."""
    k, s = fit.coefficients[c.name], fit.sigma[c.name]
    to_pct = a.dt_s / a.bags.hot_g * 100.0
    per_unit_pct = float(signature.sum()) * to_pct
    in_row_pct = float(operating_points_g_s(a)[signature != 0].sum()) * to_pct if c.in_operating_points else 0.0
    whole = k + (in_row_pct / per_unit_pct if per_unit_pct else 0.0)
    return AddedEffect(candidate=c, coefficient=whole, sigma=s, flow_g_s=k * signature,
                       share_pct=k * per_unit_pct + in_row_pct, share_sigma_pct=s * abs(per_unit_pct),
                       in_row_pct=in_row_pct)


@dataclass(frozen=True)
class _Run:
    """What every assembly of one run's result shares: its facts, the candidates in play and the bars."""

    a: LoopFacts
    signatures: dict[str, np.ndarray]
    by_name: dict[str, Candidate]
    untested: list[CandidateOutcome]  # "not recorded", "no signal", and "not added" by the window (lookalike.py)
    loop: LoopOptions
    library: tuple[Candidate, ...]


def _with_profiled(r: _Run, fit: JointFit) -> JointFit:
    """The bins reject its absence though it gains too little out of sample: in, by its profile (not a shift of the
    operating points, whose fuel the model's operating-points row holds, so its absence is never rejected)."""
    rejected_absent = tuple(n for n in r.signatures if n not in fit.chosen and not r.by_name[n].in_operating_points
                            and profile(r.a, fit, n).separable)
    if not rejected_absent:
        return fit
    return joint_fit(r.a, r.signatures, r.by_name, r.loop.min_gain, profiled=rejected_absent)


def _closed(r: _Run) -> tuple[ResidualResult, JointFit]:
    """The joint fit, what its profile lets in beside it, and the result of the fit kept."""
    first = joint_fit(r.a, r.signatures, r.by_name, r.loop.min_gain)
    fit = _with_profiled(r, first)
    result = _assemble(r, fit)
    if fit.profiled and result.outside_library:  # the profile's test holds where what is left is noise, not here
        return _assemble(r, first, withdrawn=fit.profiled), first
    return result, fit


def _window_only(r: _Run, fit: JointFit, result: ResidualResult) -> dict[str, str]:
    """In a flagged run, each candidate whose fuel does not follow its signal at the window (lookalike.py) and whose
    absence the bins outside the window do not reject: its gain came from the window. Name -> why it is withdrawn."""
    out = {}
    for name, shape in result.window_shapes.items():
        held = outside_window(r.a, fit, name) if shape.statistic > r.loop.max_lookalike else None
        if held is not None and not held.separable:
            lo, hi = held.share_interval_pct
            out[name] = (f"{shape.sentence(r.loop.max_lookalike)}; the bins outside the window do not reject "
                         f"its absence ([{lo:+.2f}, {hi:+.2f}] pt): its gain came from the window, which holds an "
                         f"effect outside the library, so not added")
    return out


def close_loop(a: LoopFacts, loop: LoopOptions = LoopOptions(), library: tuple[Candidate, ...] = LIBRARY
               ) -> ResidualResult:
    """Find, explain and close the residual of one analysed run, from its facts (which it only reads)."""
    signatures, untested = candidate_signatures(PhasePair(a), a.bags.hot_g, library)
    r = _Run(a, signatures, {c.name: c for c in library}, untested, loop, library)
    result, fit = _closed(r)
    while result.outside_library and (gone := _window_only(r, fit, result)):  # each pass withdraws one or more
        r = replace(r, signatures={n: s for n, s in r.signatures.items() if n not in gone},
                    untested=r.untested + [CandidateOutcome(r.by_name[n], "not added", why) for n, why in gone.items()])
        result, fit = _closed(r)
    return replace(result, shape=describe(a, result)) if result.unexplained else result


def _profiled(a: LoopFacts, fit: JointFit, added: list[AddedEffect], beside: JointFit) -> list[AddedEffect]:
    """Each added effect without direct evidence with its profile, everything else refitted as in ``beside``, and
    named with what the engine file lacks where the lacks could hold its share (separable.held_by_lacks)."""
    return [e if e.candidate.name in fit.forced else _with_profile(a, beside, e) for e in added]


def _with_profile(a: LoopFacts, beside: JointFit, e: AddedEffect, partner: str | None = None) -> AddedEffect:
    """Its profile beside ``beside`` (``partner``: named not separable from it whatever the profile), and where the
    engine file's lacks could hold its share, named with them (separable.held_by_lacks)."""
    name = e.candidate.name
    s = profile(a, beside, name, e.in_row_pct, partner=partner)
    return replace(e, separability=held_by_lacks(a, beside, name, e.share_pct, s, e.in_row_pct))


def _widened(e: AddedEffect, held: list[Separability | None]) -> AddedEffect:
    """Its profile (beside the probe), its interval also holding what the other profiles allowed (and the share)."""
    s = e.separability
    if s is None:
        return e
    ends = [*s.share_interval_pct, e.share_pct] + [v for t in held if t is not None for v in t.share_interval_pct]
    return replace(e, separability=replace(s, share_interval_pct=(min(ends), max(ends))))


def _again(a: LoopFacts, fit: JointFit, beside: JointFit, e: AddedEffect, lookalike: bool) -> AddedEffect:
    """Profiled beside the probe, holding what it had alone; a look-alike (its fuel does not follow its signal at the
    window, lookalike.py) named not separable from the probe, holding what the bins outside the window give it."""
    again = _with_profile(a, beside, e, partner=PROBE if lookalike else None)
    outside = [outside_window(a, fit, e.candidate.name, e.in_row_pct)] if lookalike else []
    return _widened(again, [e.separability, *outside])


def _beside_outside(r: _Run, fit: JointFit, result: ResidualResult, notes: list[str]
                    ) -> tuple[ResidualResult, list[str]]:
    """A flagged run: each profiled effect profiled again beside residual/window.py's probe, whose fuel it may have
    taken, so its share does not come out as a narrow number where it may be the outside one's (issue 30)."""
    a, bar = r.a, r.loop.max_lookalike
    beside = fit_with_probe(a, fit)
    profiled = [e for e in result.added if e.separability is not None]
    if beside is None or not profiled:
        return result, notes
    alone = {e.separability.sentence(e.candidate.name) for e in profiled if e.separability is not None}
    shapes = {n: w for n, w in result.window_shapes.items() if w.statistic > bar}
    notes = notes + [f"{n}: {w.sentence(bar)}" for n, w in shapes.items()]
    again = {e.candidate.name: _again(a, fit, beside, e, e.candidate.name in shapes) for e in profiled}
    added = [again.get(e.candidate.name, e) for e in result.added]
    notes = [n for n in notes if n not in alone] + [e.separability.sentence(e.candidate.name) for e in again.values()
                                                    if e.separability is not None]
    return replace(result, added=added), notes


def _shapes(a: LoopFacts, fit: JointFit) -> dict[str, WindowShape]:
    """The split test at the window of every chosen candidate without direct evidence, where it can run."""
    shapes = {n: window_shape(a, fit, n) for n in fit.chosen if n not in fit.forced}
    return {n: w for n, w in shapes.items() if w is not None}


def _assemble(r: _Run, fit: JointFit, withdrawn: tuple[str, ...] = ()) -> ResidualResult:
    """The result of one joint fit: the effects it chose, the evidence, the verdict and its notes."""
    a, by_name, min_gain = r.a, r.by_name, r.loop.min_gain
    pair = PhasePair(a)
    added = _profiled(a, fit, [_effect(a, by_name[n], r.signatures[n], fit) for n in fit.chosen], fit)
    outcomes = r.untested + [_outcome(by_name[n], fit, min_gain) for n in r.signatures]
    notes = [f"{o.candidate.name}: {o.reason}" for o in outcomes if o.candidate.name in fit.forced]
    notes += [e.separability.sentence(e.candidate.name) for e in added if e.separability is not None]
    notes += [f"{n}: its profile rejects its absence, but the run holds an effect outside the library (what is left "
              f"is not the noise that test assumes): not added" for n in withdrawn]
    notes += [f"{o.candidate.name}: {o.reason}" for o in r.untested if o.status == "not added"]
    if fit.chosen:  # a candidate the run cannot test leaves its fuel to whichever look-alike was tested
        notes += [f"{o.candidate.name} could not be tested ({o.reason}): {', '.join(fit.chosen)} may stand in part "
                  f"for it" for o in outcomes if o.status == "not recorded"]
    held = held_off_lockup(a, pair)
    if held is not None:  # where the fit did not choose it, the part inside the row on the held-off rows
        effect, note = held
        if effect.candidate.name not in fit.chosen:
            added.append(effect)
        outcomes = [o for o in outcomes if o.candidate.name != effect.candidate.name]
        outcomes.append(CandidateOutcome(effect.candidate, "added", note))
        notes.append(f"{effect.candidate.name}: {note}")
    order = {c.name: i for i, c in enumerate(r.library)}
    outcomes.sort(key=lambda o: order[o.candidate.name])
    # one rule with or without a candidate: the readings are always the fitted ones (issue 30)
    result = ResidualResult(residual=residual_of(a), operating_points_g_s=operating_points_g_s(a),
                            model_shift_g_s=_model_shift_g_s(a, fit.weights), added=added, outcomes=outcomes,
                            gains=fit.gains, min_gain=min_gain, max_rms_pct=r.loop.max_rms_pct,
                            max_final_pct=r.loop.max_final_pct, max_absorbed_pct=r.loop.max_absorbed_pct,
                            max_drift=r.loop.max_drift, max_move=r.loop.max_move, intervals_pct=a.intervals_pct,
                            window=window_test(a, fit), max_window=r.loop.max_window,
                            window_shapes=_shapes(a, fit), max_lookalike=r.loop.max_lookalike,
                            lack_sigma_g=a.lack_sigma_g,
                            reading=fit.weights, reading_shares_pct=reading_shares_pct(a, fit.weights),
                            central_shares_pct=reading_shares_pct(a, {CHOSEN: 1.0}), notes=notes)
    if not result.outside_library:
        return result
    result, notes = _beside_outside(r, fit, result, notes)
    notes = notes + [result.absorbed_sentence()] + [  # what entered without signals of its own may stand for it
        f"{e.candidate.name} entered without signals that show its fuel by themselves: it may stand in part for "
        f"the effect outside the library" for e in added if e.candidate.name not in fit.forced]
    return replace(result, notes=notes, absorbed_where=moved_spans(a, _reading_move_g_s(a, fit.weights)))
