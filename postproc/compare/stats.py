"""A group's estimate of each share and the difference of two groups, with a 95 % interval.

Each group's estimate is the mean over its runs; its half-width combines, in quadrature:

- the shares' own intervals (results/intervals.py: the viscosity exponent, the modelling
  choices, the fuel map, the rows), the mean of its runs' half-widths: most of it is the same
  for both groups (one engine file, one model) and would partly cancel in a difference, so
  adding it in quadrature is on the safe side;
- the bags' noise (intervals.BAG_NOISE_PCT per bag, 1 sigma) on the measured increase, over
  the square root of the group's runs (the effects' intervals carry the bags' part already);
- the test-to-test spread of a group with repeats: Student's t (95 %) times the standard
  error of its mean. A single run has no spread to show; only repeats measure it.

A difference is *real* when it lies outside the combined half-width of its two estimates;
otherwise it is within what the model's intervals, the bags and repeated tests vary by.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from postproc.results.intervals import BAG_NOISE_PCT, Z95

REAL, SAME = "real difference", "no difference"


@dataclass(frozen=True)
class Estimate:
    mean: float
    runs: int
    share_hw: float  # the shares' own intervals
    bag_hw: float  # the bags' noise
    spread_hw: float  # test-to-test (0 with one run)

    @property
    def halfwidth(self) -> float:
        return float(np.sqrt(self.share_hw ** 2 + self.bag_hw ** 2 + self.spread_hw ** 2))


def estimate(values: list[float], halfwidths: list[float], key: str) -> Estimate:
    """One group's mean of one share (``key``) and its half-width's parts."""
    n = len(values)
    mean = float(np.mean(values))
    share_hw = float(np.mean(halfwidths)) if halfwidths else 0.0
    bag_hw = 0.0
    if key == "measured":  # cold bag / hot bag - 1: two bags' noise
        bag_hw = Z95 * BAG_NOISE_PCT * np.sqrt(2.0) * (1.0 + mean / 100.0) / np.sqrt(n)
    spread_hw = float(stats.t.ppf(0.975, n - 1) * np.std(values, ddof=1) / np.sqrt(n)) if n > 1 else 0.0
    return Estimate(mean, n, share_hw, float(bag_hw), spread_hw)


@dataclass(frozen=True)
class Difference:
    key: str
    base: Estimate
    other: Estimate

    @property
    def value(self) -> float:
        return self.other.mean - self.base.mean

    @property
    def halfwidth(self) -> float:
        return float(np.hypot(self.base.halfwidth, self.other.halfwidth))

    @property
    def verdict(self) -> str:
        return REAL if abs(self.value) > self.halfwidth else SAME

    def as_dict(self) -> dict[str, float | str | int]:
        parts = {f"{name}_{part}_pt": round(getattr(e, f"{part}_hw"), 4) for name, e in (("base", self.base),
                 ("other", self.other)) for part in ("share", "bag", "spread")}
        return {"base": round(self.base.mean, 4), "other": round(self.other.mean, 4),
                "difference": round(self.value, 4), "halfwidth": round(self.halfwidth, 4),
                "interval": [round(self.value - self.halfwidth, 4), round(self.value + self.halfwidth, 4)],
                "verdict": self.verdict, "runs": [self.base.runs, self.other.runs], **parts}
