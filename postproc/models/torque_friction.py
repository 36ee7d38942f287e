"""How much of the cold engine's extra friction the ECU's torque signal already shows.

EMS_EngTorqueAct is the ECU's own torque model, not a torque meter. An ECU that infers torque
from the air charge with a warm friction table reports a cold engine's extra friction as extra
output torque; one with a coolant-corrected table reports little of it. The operating-points row
(hot map at the cold phase's speed and torque) would then count again, as "the cold phase ran at
higher torque", fuel the lubricant row already holds.

The data tell the share phi where both phases run the same operating point with the same
drivetrain: same gear, converter locked in both, the same engine speed, fuelled and pulling.
There the same wheel work needs the same brake torque, so the cold-minus-hot torque the ECU
reports is load it sees, and phi is its regression on the lubricant model's own extra torque
(through the origin; its sigma by a 20-block jackknife). phi is clipped to 0..1: an ECU torque
cannot hold more friction than there is, nor less than none; and it is taken only where the data
show it, above two sigma: on the project's simulator (whose torque signal is the brake torque)
phi reads 0.05-0.10 +- 0.11-0.16, and taking that noise would move the row by up to 0.4 pt.
Whatever else loads the cold engine at the same operating point (a gearbox's cold oil, the
alternator) shows there too, and is carved out of the operating-points row with it: that row is
the fuel of running at other speeds (raised idle, converter slip, another gear, the drivers'
differences), not of loads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAME_SPEED_FRACTION = 0.02  # within 2 % of the hot phase's engine speed: the same operating point
MIN_ROWS = 100  # fewer shared rows than this (10 s) tell nothing
BLOCKS = 20
SHOWN_SIGMAS = 2.0  # phi is taken where it stands this many sigma above none


@dataclass(frozen=True)
class TorqueFriction:
    """phi as used, its jackknife sigma, the rows it was measured on (0: nothing to measure on) and the
    regression's own value (phi is 0 where that is within two sigma of none)."""

    share: float
    sigma: float
    rows: int
    measured: float = 0.0


def shared_points(cold, hot) -> np.ndarray:
    """Rows where both phases run the same operating point: same speed, fuelled, pulling, and where the
    TCU is recorded, the same gear with the converter locked in both (an open converter's slip differs)."""
    same = (np.abs(cold.speed_rpm - hot.speed_rpm) < SAME_SPEED_FRACTION * hot.speed_rpm) \
        & (cold.torque_nm > 0.0) & (hot.torque_nm > 0.0) \
        & (cold.fuelled_fraction > 0.99) & (hot.fuelled_fraction > 0.99)
    if cold.gear is not None and hot.gear is not None:
        same &= cold.gear == hot.gear
    if cold.converter_locked is not None and hot.converter_locked is not None:
        same &= cold.converter_locked & hot.converter_locked
    return same


def measure(cold, hot, extra_friction_nm: np.ndarray) -> TorqueFriction:
    """phi: the cold-minus-hot ECU torque at shared operating points regressed on the modelled extra friction."""
    same = shared_points(cold, hot) & np.isfinite(extra_friction_nm) & np.isfinite(cold.torque_nm - hot.torque_nm)
    x = extra_friction_nm[same]
    if same.sum() < MIN_ROWS or not np.any(x > 0):
        return TorqueFriction(0.0, 0.0, 0)
    y = (cold.torque_nm - hot.torque_nm)[same]
    xy, xx = x * y, x * x
    phi = float(xy.sum() / xx.sum())
    blocks = np.array_split(np.arange(x.size), BLOCKS)
    jack = np.array([np.delete(xy, b).sum() / np.delete(xx, b).sum() for b in blocks])
    sigma = float(np.sqrt((BLOCKS - 1) / BLOCKS * np.sum((jack - jack.mean()) ** 2)))
    shown = phi > SHOWN_SIGMAS * sigma
    return TorqueFriction(float(np.clip(phi, 0.0, 1.0)) if shown else 0.0, sigma, int(same.sum()), phi)
