"""The paper's bag closure, bounded by physics: the UA of eq. 10 that makes the model meet the cold bag.

The paper fits UA so that its model ends on the measured cold bag. That always closes,
so a closed bag proves nothing about the split; worse, the fitted UA can come out
negative (the other terms already exceed the measured penalty: one of them is
overstated, or the bags are noisy) or very large (an effect the model lacks is being
booked as wall heat). Here UA is bounded to 0..UA_MAX_W_PER_K and a fit on a bound is
reported as such with what it implies, never as a plain result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UA_MAX_W_PER_K = 1000.0  # ~7x the simulated engine's; a 1-2 l engine's cold walls take 100-300 W/K
LARGE_FACTOR = 2.0  # a closing UA this many times the engine file's is reported as suspicious


@dataclass(frozen=True)
class Closure:
    ua_w_per_k: float  # within the bounds
    unbounded_ua_w_per_k: float  # what the bag alone asks for
    bound: str | None  # "lower", "upper" or None
    engine_file_ua_w_per_k: float
    gap_pct: float  # measured increase minus everything else but the hardware term, % of the hot bag
    note: str

    def as_dict(self) -> dict:
        return {"ua_w_per_k": round(self.ua_w_per_k, 2), "unbounded_ua_w_per_k": round(self.unbounded_ua_w_per_k, 2),
                "bound": self.bound, "bounds_w_per_k": [0.0, UA_MAX_W_PER_K],
                "engine_file_ua_w_per_k": self.engine_file_ua_w_per_k, "gap_pct": round(self.gap_pct, 4),
                "note": self.note}


def bag_closing_ua(shares_pct: dict[str, float], hardware_per_ua_pct: float, engine_ua_w_per_k: float) -> Closure:
    """UA that closes the model (paper's effects plus operating points) to the bags, bounded.

    ``hardware_per_ua_pct``: eq. 10's share per W/K (it is linear in UA)."""
    others = sum(v for k, v in shares_pct.items() if k in ("lubricant", "catalyst_ignition", "catalyst_evvt",
                                                           "operating_points"))
    gap = shares_pct["measured"] - others
    if hardware_per_ua_pct <= 0:
        return Closure(engine_ua_w_per_k, float("nan"), None, engine_ua_w_per_k, gap,
                       "the cold phase's coolant is never below the hot phase's: eq. 10 cannot close the bag")
    unbounded = gap / hardware_per_ua_pct
    ua = float(np.clip(unbounded, 0.0, UA_MAX_W_PER_K))
    if unbounded < 0:
        bound = "lower"
        note = (f"at its lower bound UA = 0: the other terms already exceed the measured penalty by {-gap:.2f} pt, "
                "so one of them is overstated (or the bags are off); not a result")
    elif unbounded > UA_MAX_W_PER_K:
        bound = "upper"
        note = (f"at its upper bound {UA_MAX_W_PER_K:g} W/K (the bag asks for {unbounded:.0f}): an effect the model "
                "lacks is being booked as wall heat; not a result")
    else:
        bound = None
        note = f"closes the bags within the bounds 0..{UA_MAX_W_PER_K:g} W/K (engine file: {engine_ua_w_per_k:g} W/K)"
        if unbounded > LARGE_FACTOR * engine_ua_w_per_k:
            note += (f"; {unbounded / engine_ua_w_per_k:.1f}x the engine file's: likely an effect the model lacks, "
                     "booked as wall heat")
    return Closure(ua, float(unbounded), bound, engine_ua_w_per_k, float(gap), note)
