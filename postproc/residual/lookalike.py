"""Whether an added candidate's fuel follows its own signal in and out of the catalyst-heating window (issue 30).

A candidate without direct evidence (gearbox oil drag: TCU_OilTemp's viscosity history) enters by what it
removes of the residual. Beside an effect outside the library that sits while the ECU heats the catalyst (a
post-injection for the light-off), a history that is largest early takes that fuel: on the simulator's matrix
drag entered so beside ``post_injection`` in 4 of 9 runs, with a share of 1.8-2.6 pt where its truth is 0. Its
own signal says how its fuel splits between the window and the rest of the phase; an effect's fuel follows that
split, a look-alike's does not. So its column is split at the window into two, each with its coefficient, fitted
beside the model's readings and the other chosen candidates as in ``joint``; the statistic is the drop of the
bins' squared error the split brings, in units of the bins' noise variance from bin-to-bin differences (as
``window.py``'s): about a chi-square of one degree where the fuel follows its signal.

Where it does not (beyond ``thresholds.MAX_LOOKALIKE``) in a run flagged as holding an effect outside the library,
the window's fuel is not put down to it: profiled on the bins outside the window alone, either those bins do not
reject its absence (its gain came from the window: the loop withdraws it) or they do, and it is named not
separable from the outside effect, with their joint share, its interval holding what the rest of the phase allows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from postproc.residual.bins import bin_grams
from postproc.residual.facts import LoopFacts
from postproc.residual.joint import JointFit, solve
from postproc.residual.separable import Separability, profile
from postproc.residual.window import probe_column


@dataclass(frozen=True)
class WindowShape:
    """How a chosen candidate's fuel splits at the window against its signal's split (points of the hot bag)."""

    statistic: float  # the split's drop of the bins' squared error, in units of their noise variance
    inside_pct: float  # what it takes inside the window, fitted on its own there
    predicted_pct: float  # what its signal puts there at the coefficient the rest of the phase gives

    def sentence(self, bar: float) -> str:
        return (f"while the ECU heats the catalyst it takes {self.inside_pct:+.2f} pt where its own signal, "
                f"at what the rest of the phase gives it, puts {self.predicted_pct:+.2f}: "
                f"{self.statistic:.1f} x the bins' noise (bar {bar:g})")


def window_bins(a: LoopFacts) -> np.ndarray | None:
    """The 10 s bins that hold fuel burned while the ECU heats the catalyst; None without a window."""
    column = probe_column(a)
    return None if column is None else bin_grams(column, a.dt_s) > 0


def window_shape(a: LoopFacts, fit: JointFit, name: str) -> WindowShape | None:
    """The split test of a chosen candidate; None without a window or where its signal sits all on one side."""
    inside, d = window_bins(a), fit.design
    if inside is None or d is None or name not in fit.chosen:
        return None
    x, y, low, high, n_mix = d(fit.chosen)
    j = n_mix + fit.chosen.index(name)
    column = x[:, j]
    if not (np.any(column[inside] != 0) and np.any(column[~inside] != 0)):
        return None
    joined = y - x @ solve(x, y, low, high, n_mix)
    split = np.column_stack([x, np.where(inside, column, 0.0)])
    split[:, j] = np.where(inside, 0.0, column)
    c = solve(split, y, np.append(low, low[j]), np.append(high, high[j]), n_mix)
    left = y - split @ c
    noise = float(np.var(np.diff(left))) / 2.0
    drop = float(np.sum(joined ** 2) - np.sum(left ** 2))
    per_unit_inside = float(column[inside].sum()) / a.bags.hot_g * 100.0
    return WindowShape(statistic=max(drop, 0.0) / noise if noise > 0 else 0.0,
                       inside_pct=float(c[-1]) * per_unit_inside, predicted_pct=float(c[j]) * per_unit_inside)


def outside_window(a: LoopFacts, fit: JointFit, name: str, in_row_pct: float = 0.0) -> Separability | None:
    """The candidate's profile on the bins outside the window alone: what the rest of the phase holds of it."""
    inside = window_bins(a)
    return None if inside is None else profile(a, fit, name, in_row_pct, bins=~inside)
