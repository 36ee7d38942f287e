"""Greedy forward selection: add the candidate that lowers the out-of-sample error most, while it earns it.

A candidate enters only if, with the ones already in, it lowers the cross-validated
error by at least ``min_gain`` (a share of the current error) and its fitted
coefficient stays inside its physical bounds: a coefficient pushed onto a bound means
that the residual has a shape the effect's physics cannot make, so it is not that
effect, however much of the residual it would soak up.

Half of the error left is a high bar on purpose: with the drivers' differences out of
the scored bins, an effect of the library that is in the data takes most of it (0.8 to
0.97 on the simulated vehicle), while a wrong candidate soaking up part of an effect
outside the library (the transmission drag's slow decay against a heater's first
minute) took up to 0.42. Missing a weak effect leaves an unexplained residual, which is
reported; adding a wrong one would be believed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from postproc.residual.fit import Score, score
from postproc.residual.thresholds import MIN_GAIN


@dataclass(frozen=True)
class Step:
    """One candidate tried at one step of the selection."""

    step: int
    name: str
    cv_sse_g2: float
    gain: float  # share of the current out-of-sample error it removes
    at_bound: bool
    accepted: bool


@dataclass(frozen=True)
class Selection:
    chosen: list[str]
    score: Score  # of the chosen ones, in their order
    steps: list[Step]


def forward_select(columns: dict[str, np.ndarray], bounds: dict[str, tuple[float, float]], y: np.ndarray,
                   min_gain: float = MIN_GAIN) -> Selection:
    """``columns``: candidate name -> its signature per bin (g per unit coefficient)."""
    def score_of(names: list[str]) -> Score:
        x = np.column_stack([columns[n] for n in names]) if names else np.empty((y.size, 0))
        low = np.array([bounds[n][0] for n in names])
        high = np.array([bounds[n][1] for n in names])
        return score(x, y, low, high)

    chosen: list[str] = []
    current = score_of(chosen)
    steps: list[Step] = []
    while len(chosen) < len(columns):
        trials = sorted(((score_of(chosen + [n]), n) for n in columns if n not in chosen),
                        key=lambda t: t[0].cv_sse_g2)
        winner = None
        for trial, name in trials:
            gain = 1.0 - trial.cv_sse_g2 / current.cv_sse_g2 if current.cv_sse_g2 > 0 else 0.0
            accepted = winner is None and gain >= min_gain and not trial.at_bound[-1]
            steps.append(Step(len(chosen) + 1, name, trial.cv_sse_g2, gain, bool(trial.at_bound[-1]), accepted))
            if accepted:
                winner = (trial, name)
        if winner is None:
            break
        current, name = winner
        chosen.append(name)
    return Selection(chosen, current, steps)
