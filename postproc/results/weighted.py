"""A share's interval from its scenarios weighted by how well the run supports them, not their envelope.

An envelope of every scenario not ruled out is as wide as the worst of them, however badly it fits.
Here each scenario is one of three kinds (``kind``):

- a reading: an alternative the data weigh against the others (the other friction temperature, EVO
  loss and wall temperature, the dyno's film readings, UA's heat-flow readings, what EMS_EngTorqueAct
  holds, the order of evaluation). Its weight is its likelihood on the run's measured curve (the
  cold-hot increase along the phase, shares.measured_curve_pct): exp(-rms^2 / 2 s^2) with s the chosen
  reading's RMS, one effective degree of freedom, because the model's own error, not the bags' noise,
  sets that residual and it is correlated along the whole phase (a weight that believed every 100 ms
  row would pick whichever reading fills an unmodelled effect's fuel). Without a measured curve, alike.
- noise: the ends of an input measured with an error (i at +-1.96 sigma, the data map's slopes) or an
  upper estimate of one (the map's resolution): a sigma each, max |end - chosen| / 1.96, in quadrature.
  An input measured with an error is continuous, so the run weighs it as it weighs the readings: a
  posterior over it (``Weights.noise``, on THETA in units of its sigma), its measured error the prior
  (a normal) and the same one-degree-of-freedom likelihood of the curve, the shares and the curve taken
  linear in it between the chosen value and each end; its mean moves the middle, its spread is the sigma.
  The map's resolution is an upper estimate, not a measured error, and stays as it is.
- a lack: what the engine file lacks, a class's range (engine_defaults.py, structural.py), taken as
  uniform over [chosen, its ends] (a sigma of range / sqrt(12) about its middle); each named, with what
  it costs (``lack_costs``: the interval's width with it less without it).

The share's distribution is the mixture of the readings, each a normal about its share moved by the
lacks' middles, with the noise and lack sigmas in quadrature; the interval is that mixture's central
``level`` (LEVELS: 50, 80 and 95 %). Each of these terms (``terms``: the readings, each noise group, each
lack) can be left out (``leave_out``), so that what each costs in width can be measured (``shares.term_costs``);
so can each group of readings (``READING_GROUPS``: what the data leave open, and what would settle it), for the
report's table of what a measurement would narrow (``shares.open_costs``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

import numpy as np

Z95 = 1.96
LEVELS = (0.50, 0.80, 0.95)
NOISE_PREFIXES = ("i=", "map, ", "data map")
STANDARD_NORMAL = NormalDist()
POSTERIOR_NOISE = ("i=", "data map")  # inputs measured with an error, at -1.96 and +1.96 sigma (in that order)
THETA = np.linspace(-4.0, 4.0, 161)  # such an input's deviation from its value, in units of its sigma
READINGS = "readings"  # the term of the readings' mixture: left out, only the chosen reading stays
# A reading's group: the part of its name that marks it (structural.py, intervals.py), what the data leave open
# there, and the measurement that would settle it ("" where none can: a modelling choice). A reading may be in two.
READING_GROUPS = {
    "dyno film": ("the warm-up's film weight with its i and UA (one warm-up at one speed and load: a ridge)",
                  "a head thermocouple on the dyno warm-up (fit-friction's --wall-temp)"),
    ", UA ": ("how eq. 10's UA moves from the dyno's operating point to the cycle's heat flow",
              "UA fitted on dyno warm-ups at two loads"),
    "EMS_EngTorqueAct holds": ("how much of the cold friction EMS_EngTorqueAct holds (the ECU's torque model)",
                               "a torque meter on the cold phase"),
    "friction_temperature=": ("the friction on the sump oil or on the film estimate", "a bearing or film thermocouple"),
    "evo_loss=": ("the EVO loss's form (linear in the advance or polytropic)",
                  "a cylinder-pressure trace with the EVO advanced"),
    "wall_temperature=": ("which of the run's temperatures eq. 10's walls follow", ""),
    "effects at the cold points": ("the order of evaluation (the effects on the hot or the cold phase's points)", ""),
}


def reading_groups(name: str) -> list[str]:
    """The READING_GROUPS a reading's scenario belongs to (none for the chosen reading)."""
    return [] if name == "chosen" else [g for g in READING_GROUPS if g in name]


# A lack's scenarios start with its prefix; the sentence names it in the report (the engine file's own words).
LACKS = {"assumed FMEP": "no [friction] fmep_hot_bar (the class's FMEP)",
         "assumed spark loss": "no [spark] sweep (the class's retard loss)",
         "polytropic EVO": "no [valves] compression_ratio and expansion_polytropic (the expansion)",
         "cold MBT": "no [spark] mbt_cold_shift_deg_per_k (a cold MBT sweep)",
         "UA fitted at": "no [heat] ua_fuel_g_per_s (UA's operating point)",
         "class i=": "no [[friction.dyno_alternatives]] (the warm-up's readings of i)"}


def kind(name: str) -> str:
    """"reading", "noise" or the lack's prefix (a key of LACKS)."""
    lack = next((p for p in LACKS if name.startswith(p)), None)
    if lack is not None:
        return lack
    return "noise" if name.startswith(NOISE_PREFIXES) else "reading"


def terms(names: list[str] | dict) -> list[str]:
    """The terms a share's interval is made of, in the order of ``names``: READINGS (where there is a reading
    besides the chosen one), each noise group (its prefix) and each lack (its prefix)."""
    out: list[str] = []
    for name in names:
        k = kind(name)
        term = READINGS if k == "reading" else next(p for p in NOISE_PREFIXES if name.startswith(p)) \
            if k == "noise" else k
        if term not in out and name != "chosen":
            out.append(term)
    return out


@dataclass(frozen=True)
class Weights:
    """What the run's measured curve says: each reading's weight (sum 1) and, per noise group of
    POSTERIOR_NOISE, its posterior on THETA (sum 1); a group without one keeps its measured sigma."""

    readings: dict[str, float] = field(default_factory=dict)
    noise: dict[str, np.ndarray] = field(default_factory=dict)


def curve_weights(totals: dict[str, np.ndarray], measured: np.ndarray | None,
                  measured_inputs: tuple[str, ...] = POSTERIOR_NOISE) -> Weights:
    """Each reading's weight from its total curve's RMS against the measured curve, and the posterior of each
    input measured with an error (module docstring; ``measured_inputs``: the groups of POSTERIOR_NOISE whose
    sigma was measured: a default sigma is no prior to weigh)."""
    readings = [n for n in totals if kind(n) == "reading"]
    if measured is None or "chosen" not in totals:
        return Weights({n: 1.0 / len(readings) for n in readings})
    rms = {n: float(np.sqrt(np.nanmean((measured - totals[n]) ** 2))) for n in readings}
    scale = max(rms["chosen"], 1e-9)
    best = min(rms.values())
    raw = {n: float(np.exp(-0.5 * (r * r - best * best) / (scale * scale))) for n, r in rms.items()}
    total = sum(raw.values())
    noise = {}
    for group in measured_inputs:
        ends = [totals[n] for n in totals if n.startswith(group)]
        if len(ends) == 2:
            noise[group] = _posterior(totals["chosen"], ends, measured, scale)
    return Weights({n: v / total for n, v in raw.items()}, noise)


def _along(chosen: Any, ends: Any, theta: np.ndarray) -> Any:
    """The values (a share, or a curve) at each THETA, linear between the chosen value and the end on that side
    (``ends``: at -1.96 and +1.96 sigma), rows of THETA first."""
    t = theta.reshape((-1,) + (1,) * np.ndim(chosen)) / Z95
    lower, upper = ends
    return chosen + np.where(t > 0, t * (upper - chosen), -t * (lower - chosen))


def _posterior(chosen: np.ndarray, ends: list[np.ndarray], measured: np.ndarray, scale: float) -> np.ndarray:
    """An input's posterior on THETA: its normal prior times the curve's likelihood, one degree of freedom with
    the chosen reading's RMS ``scale`` (as the readings' weights). The curve is linear in THETA on each side, so
    its mean square misfit is a quadratic in it: three means per side, not a curve per point of THETA."""
    residual = measured - chosen
    mean_square = np.empty_like(THETA)
    for side, end in ((THETA <= 0, ends[0]), (THETA > 0, ends[1])):
        move = end - chosen
        s = np.abs(THETA[side]) / Z95
        mean_square[side] = np.nanmean(residual ** 2) - 2.0 * s * np.nanmean(residual * move) \
            + s * s * np.nanmean(move ** 2)
    log_p = -0.5 * THETA ** 2 - 0.5 * (mean_square - mean_square.min()) / (scale * scale)
    p = np.exp(log_p - log_p.max())
    return p / p.sum()


def _parts(values: dict[str, float], noise: dict[str, np.ndarray], leave_out: str | None
           ) -> tuple[dict[str, float], float, float]:
    """Readings' shares, the summed shift of the middle (the lacks' middles, the noise posteriors' means) and the
    sigma of noise and lacks (no floor), with the term ``leave_out`` (``terms``, or a READING_GROUPS key) left out."""
    chosen = values["chosen"]
    readings, shift, var = {}, 0.0, 0.0
    groups: dict[str, list[float]] = {}
    for name, v in values.items():
        k = kind(name)
        if k == "reading":
            if name == "chosen" or (leave_out != READINGS and leave_out not in reading_groups(name)):
                readings[name] = v
            continue
        group = next(p for p in NOISE_PREFIXES if name.startswith(p)) if k == "noise" else k
        if group != leave_out:
            groups.setdefault(group, []).append(v)
    for k, vs in groups.items():
        if k in noise and len(vs) == 2:
            along = _along(chosen, np.array(vs), THETA)
            mean = float((noise[k] * along).sum())
            shift += mean - chosen
            var += float((noise[k] * (along - mean) ** 2).sum())
        elif k in NOISE_PREFIXES:
            var += (max(abs(v - chosen) for v in vs) / Z95) ** 2
        else:
            lo, hi = min(min(vs), chosen), max(max(vs), chosen)
            shift += 0.5 * (lo + hi) - chosen
            var += (hi - lo) ** 2 / 12.0
    return readings, shift, var


def interval(values: dict[str, float], weights: Weights, *, floor_pt: float, relative: float = 0.0,
             level: float = 0.95, leave_out: str | None = None) -> tuple[float, float]:
    """[lo, hi] of one share at ``level`` from every scenario's value (``values``, with "chosen");
    ``floor_pt``: the least half-width at 95 % of an error no scenario shows; ``relative``: a sigma in
    proportion to the share (the bags' noise); ``leave_out``: a term to leave out (its cost, ``terms``)."""
    readings, shift, var = _parts(values, weights.noise, leave_out)
    var += (floor_pt / Z95) ** 2 + (relative * values["chosen"]) ** 2
    names = list(readings)
    w = np.array([weights.readings.get(n, 0.0) for n in names])
    w = w / w.sum() if w.sum() > 0 else np.full(len(names), 1.0 / len(names))
    mu = np.array([readings[n] for n in names]) + shift
    sigma = max(float(np.sqrt(var)), 1e-9)  # every term left out: the readings alone
    return _quantile(mu, w, sigma, 0.5 * (1.0 - level)), _quantile(mu, w, sigma, 0.5 * (1.0 + level))


def _quantile(mu: np.ndarray, w: np.ndarray, sigma: float, p: float) -> float:
    """The p quantile of the mixture sum w N(mu, sigma^2), by bisection (scipy has no mixture quantile).

    The normal's cdf and its inverse are the standard library's (``math.erfc``, ``NormalDist``), not
    scipy.special's: importing that costs ~0.2 s of a report before its first figure can be drawn, for a
    mixture of a few readings (~6) that plain floats evaluate as fast."""
    z = STANDARD_NORMAL.inv_cdf(p)
    lo, hi = float(mu.min() + z * sigma) - 1e-9, float(mu.max() + z * sigma) + 1e-9
    pairs = list(zip(w.tolist(), mu.tolist()))
    scale = sigma * math.sqrt(2.0)  # cdf((x - m) / sigma) = erfc((m - x) / (sigma sqrt 2)) / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        below = sum(wk * 0.5 * math.erfc((m - mid) / scale) for wk, m in pairs)
        lo, hi = (mid, hi) if below < p else (lo, mid)
    return 0.5 * (lo + hi)


def lack_sigma(curves: dict[str, np.ndarray]) -> np.ndarray:
    """Per row, the sigma the engine file's lacks alone leave on a curve (scenario -> values, with "chosen"):
    each lack uniform over [chosen, its ends], in quadrature, as in ``interval``. Zero where the file lacks nothing;
    the residual loop's drift takes it as the part of what is left no reading can pin down (residual/result.py)."""
    chosen = curves["chosen"]
    groups: dict[str, list[np.ndarray]] = {}
    for name, values in curves.items():
        if (k := kind(name)) in LACKS:
            groups.setdefault(k, []).append(values - chosen)
    var = np.zeros_like(chosen, dtype=np.float64)
    for moves in groups.values():
        stacked = np.vstack([*moves, np.zeros_like(chosen)])
        var += (stacked.max(axis=0) - stacked.min(axis=0)) ** 2 / 12.0
    return np.sqrt(var)
