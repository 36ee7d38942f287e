"""Whether the data tell a chosen candidate's fuel from its look-alikes: the profile of its coefficient.

A candidate without direct evidence (gearbox oil drag: TCU_OilTemp's viscosity history) may have a
history much like the model's own open terms (the engine oil's viscosity, the coolant's deficit) or
another candidate's (an alternator's recharge decays with the warm-up too). Its fitted share alone
would then be a narrow number the data do not hold. Here its coefficient is held at each point of a
grid over its bounds while everything else (the model's readings, the other chosen candidates) is
refitted; the coefficients the bins cannot reject (the rise of their squared error within
PROFILE_CHI2 of the residual variance, one parameter at 95 %) are its interval. Where that interval
reaches its lower bound, the data cannot tell it from the term that takes its fuel as it falls (the
partner, the one whose share moves most against it): the pair is named not separable, with their
joint share and its interval over the same profile, as Table 1 does for lubricant and hardware.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from postproc.residual.facts import LoopFacts
from postproc.residual.joint import KEYS, JointFit, reading_shares_pct, solve

LACKS_PARTNER = "what the engine file lacks"
LACK_Z = 1.96  # the lacks' sigma on the cumulative excess at 95 %, as Table 1's intervals take them
PROFILE_POINTS = 25
PROFILE_CHI2 = 3.84  # chi-square, one degree of freedom, 95 %
AT_BOUND = 0.05  # of the bounds' span: an interval reaching this near the lower bound reaches it


@dataclass(frozen=True, kw_only=True)
class Separability:
    """A chosen candidate's interval over the profile, and where it reaches its bound, the pair it is not told from."""

    share_interval_pct: tuple[float, float]
    separable: bool
    partner: str | None = None  # a row of Table 1 (the model's reading), another candidate, or LACKS_PARTNER
    joint_pct: float | None = None
    joint_interval_pct: tuple[float, float] | None = None
    lacks_open_pct: float | None = None  # where its partner is LACKS_PARTNER: what the lacks leave open (held_by_lacks)

    def sentence(self, name: str) -> str:
        lo, hi = self.share_interval_pct
        if self.lacks_open_pct is not None:
            return (f"{name} not told from what the engine file lacks: the class defaults that stand in for it "
                    f"leave {self.lacks_open_pct:.2f} pt of the cumulative excess open (95 %), more than {name}'s "
                    f"share, and may misfit where it takes fuel; its interval reaches its lower bound, "
                    f"[{lo:+.2f}, {hi:+.2f}] pt")
        if self.separable or self.joint_interval_pct is None:
            return f"{name}: the bins hold its share within [{lo:+.2f}, {hi:+.2f}] pt"
        jlo, jhi = self.joint_interval_pct
        return (f"{name} and {self.partner} not separable: the bins hold {name} anywhere in [{lo:+.2f}, {hi:+.2f}] "
                f"pt with {self.partner} taking its fuel; read their sum, {self.joint_pct:+.2f} "
                f"[{jlo:+.2f}, {jhi:+.2f}] pt")


def _shares(a: LoopFacts, fit: JointFit, c: np.ndarray, pct_per_unit: dict[str, float]) -> dict[str, float]:
    """Table 1's rows under the reading c holds, and each chosen candidate's share on top (pt)."""
    assert fit.design is not None
    n_mix = len(fit.design.names)
    shares = reading_shares_pct(a, dict(zip(fit.design.names, c[:n_mix].tolist())))
    return shares | {n: float(c[n_mix + j]) * pct_per_unit[n] for j, n in enumerate(fit.chosen)}


def profile(a: LoopFacts, fit: JointFit, name: str, in_row_pct: float = 0.0, *, bins: np.ndarray | None = None,
            partner: str | None = None) -> Separability:
    """The profile of ``name``'s coefficient beside the chosen set (it joins it if it is not in it);
    ``in_row_pct`` the part of its share already in the operating-points row (constant along the profile);
    ``bins`` a mask of the bins fitted (all by default: residual/lookalike.py holds the window's out);
    ``partner`` named not separable from it whatever the profile (lookalike.py: the window's fuel is not its own)."""
    d = fit.design
    assert d is not None
    if name not in fit.chosen:
        fit = replace(fit, chosen=tuple(n for n in d.cols if n in fit.chosen or n == name))
    x, y, low, high, n_mix = d(fit.chosen)
    if bins is not None:
        x, y = x[bins], y[bins]
    j = n_mix + fit.chosen.index(name)
    best = solve(x, y, low, high, n_mix)
    sse_best = float(np.sum((y - x @ best) ** 2))
    s2 = max(sse_best / max(y.size - x.shape[1], 1), 1e-12)
    accepted, least = [], float(best[j])
    for k in np.linspace(low[j], high[j], PROFILE_POINTS):
        lo_k, hi_k = low.copy(), high.copy()
        lo_k[j], hi_k[j] = k, k + 1e-9
        c = solve(x, y, lo_k, hi_k, n_mix)
        if (float(np.sum((y - x @ c) ** 2)) - sse_best) / s2 <= PROFILE_CHI2:
            accepted.append(_shares(a, fit, c, d.pct_per_unit))
            least = min(least, float(k))
    accepted.append(_shares(a, fit, best, d.pct_per_unit))
    own = np.array([s[name] for s in accepted]) + in_row_pct
    interval = (float(own.min()), float(own.max()))
    if partner is None and least > low[j] + AT_BOUND * (high[j] - low[j]):  # the bins reject its lower bound
        return Separability(share_interval_pct=interval, separable=True)
    if partner is None:
        others = [k for k in (*KEYS, *fit.chosen) if k != name]
        slope = {k: float(np.polyfit(own, [s[k] for s in accepted], 1)[0]) if np.ptp(own) > 0 else 0.0
                 for k in others}
        partner = min(slope, key=slope.__getitem__)
    joint = own + np.array([s[partner] for s in accepted])
    return Separability(share_interval_pct=interval, separable=False, partner=partner, joint_pct=float(joint[-1]),
                        joint_interval_pct=(float(joint.min()), float(joint.max())))


def held_by_lacks(a: LoopFacts, fit: JointFit, name: str, share_pct: float, s: Separability,
                  in_row_pct: float = 0.0) -> Separability:
    """A separable candidate without direct evidence, where the engine file lacks something: where its share is
    within what the lacks leave open on the cumulative excess (LACK_Z x ``a.lack_sigma_g``, results/weighted.py),
    its interval reaches its lower bound and it is named with the lacks. The profile's bins see the model's
    readings only as the class defaults put them, and those misfit in shapes a candidate can fill: on the
    simulator's thin engine files (bench_residual_matrix.py --engine-variant ua-i / disp-fuel-ua, 81 runs each)
    gearbox drag entered in 9 / 22 of the 45 runs without it, each time with an interval without 0."""
    open_pct = LACK_Z * a.lack_sigma_g / a.bags.hot_g * 100.0
    if not s.separable or open_pct <= 0.0 or share_pct > open_pct:
        return s
    d = fit.design
    assert d is not None
    least = d.bounds_of(name)[0] * d.pct_per_unit[name] + in_row_pct
    lo, hi = s.share_interval_pct
    return replace(s, share_interval_pct=(min(lo, least), max(hi, share_pct)), separable=False,
                   partner=LACKS_PARTNER, lacks_open_pct=open_pct)
