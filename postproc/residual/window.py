"""Fuel the model's readings take in the catalyst-heating window: a probe fitted beside them (issue 30).

With a thin engine file the readings are open enough to take a 1-2 pt effect outside the library into their
rows (lubricant through the class's i, hardware through UA's operating point), so neither how far they moved in
units of Table 1's half-widths nor what is left after them shows it. What is left, though, is not where the
readings' own terms put fuel: lubricant's excess follows the oil's viscosity and hardware's the coolant's gap
over the whole phase, while fuel spent while the ECU heats the catalyst (a late injection, a richer mixture for
the light-off) sits in its first minute or two. The probe is a share of the measured fuel while
``CatHeatActive`` is on (an ECU signal no candidate uses; fuel spent for the catalyst goes with the fuel
burned), fitted beside the readings (free in their hull, as in ``joint``) and the chosen candidates,
coefficient >= 0. A constant flow in the window instead takes the early misfit of an alternator's or an
enrichment's shape as well (on the external set with the ua-i file 38 x the noise without any effect outside
the library, against 9.9 for the fuel's share): the fuel's own shape keeps the probe to what goes with the fuel.
Its statistic is the drop of the bins' squared error it brings, in units of the bins' noise variance from
bin-to-bin differences (which a slow shape does not inflate): about a chi-square of one degree without such an
effect. It depends on the scenarios the readings may mix, never on Table 1's interval widths. The probe is never
added as an effect: no candidate describes what it is.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from postproc.residual.bins import bin_grams
from postproc.residual.curve import measured_flows_g_s
from postproc.residual.facts import LoopFacts
from postproc.residual.joint import Design, JointFit, solve

SIGNAL = "CatHeatActive"
PROBE = "the catalyst-heating window (outside the library)"
MIN_WINDOW_S = 20.0  # a window shorter than two bins cannot be told from a bin's scatter
PROBE_MAX = 0.5  # the probe's upper bound: half the fuel burned while the catalyst heats, far above any such effect


@dataclass(frozen=True)
class WindowTest:
    """The probe's statistic, the points it takes and how long the window was."""

    statistic: float
    share_pct: float
    seconds: float


def probe_column(a: LoopFacts) -> np.ndarray | None:
    """The measured cold fuel while the ECU heats the catalyst, 0 elsewhere (g/s per row): its coefficient is the
    share of that fuel spent beyond the model. None where the signal is not recorded or the window is too short."""
    if SIGNAL not in a.cold:
        return None
    on = np.nan_to_num(a.cold[SIGNAL].to_numpy(dtype=np.float64)) > 0.5
    return on * measured_flows_g_s(a)[0] if on.sum() * a.dt_s >= MIN_WINDOW_S else None


def _with_probe(d: Design, subset: tuple[str, ...], probe_bins: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    x, y, low, high, n_mix = d(subset)
    return np.column_stack([x, probe_bins]), y, np.append(low, 0.0), np.append(high, PROBE_MAX), n_mix


def window_test(a: LoopFacts, fit: JointFit) -> WindowTest | None:
    """The probe beside the fit's readings and chosen candidates; None without a window."""
    column = probe_column(a)
    if column is None or fit.design is None:
        return None
    probe_bins = bin_grams(column, a.dt_s)
    x, y, low, high, n_mix = fit.design(fit.chosen)
    without = y - x @ solve(x, y, low, high, n_mix)
    x1, _, low1, high1, _ = _with_probe(fit.design, fit.chosen, probe_bins)
    c = solve(x1, y, low1, high1, n_mix)
    left = y - x1 @ c
    noise = float(np.var(np.diff(left))) / 2.0
    drop = float(np.sum(without ** 2) - np.sum(left ** 2))
    share = float(c[-1] * probe_bins.sum()) / a.bags.hot_g * 100.0
    return WindowTest(statistic=max(drop, 0.0) / noise if noise > 0 else 0.0, share_pct=share,
                      seconds=float(column.sum() * a.dt_s))


def fit_with_probe(a: LoopFacts, fit: JointFit) -> JointFit | None:
    """The fit with the probe as one more chosen column (for a candidate's profile beside it), None without one."""
    column = probe_column(a)
    if column is None or fit.design is None:
        return None
    d = fit.design.with_column(PROBE, bin_grams(column, a.dt_s), (0.0, PROBE_MAX), a.bags.hot_g)
    return replace(fit, chosen=(*fit.chosen, PROBE), design=d)
