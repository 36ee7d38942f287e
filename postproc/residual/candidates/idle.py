"""Raised idle speed: the idle governor holds a higher speed while the engine is cold.

On the rows where the cold phase idles (EMS_IdleActive), the engine turns faster against
the converter's stall load and its own friction; the extra fuel is the paper's model on
the cold phase's operating points minus on the hot phase's. Coefficient 1 when the map
is right at idle, bounded 0..1.5.
"""

from __future__ import annotations

import numpy as np

from postproc.residual.candidates.base import Candidate, PhasePair

SPEED, IDLE = "EMS_EngSpeed", "EMS_IdleActive"
MIN_RAISE_RPM = 50.0  # below this an idle governor's raise is jitter, not a strategy


def rows(pair: PhasePair) -> np.ndarray:
    """Rows where the cold phase idles faster than the hot phase runs."""
    n_cold, n_hot = pair.both(SPEED)
    return (pair.column(IDLE, "cold") > 0.5) & (n_cold > n_hot + MIN_RAISE_RPM)


def signature(pair: PhasePair) -> np.ndarray:
    return np.where(rows(pair), pair.operating_point_shift_g_s, 0.0)


CANDIDATE = Candidate(
    name="raised_idle", label="raised idle speed", coefficient="scale on the shift [-]", bounds=(0.0, 1.5),
    physics="model at the cold (n, tau) minus at the hot (n, tau) where the cold engine idles faster",
    signals=(SPEED, IDLE), signature=signature,
    reading=lambda v, s: f"{v:.2f} +- {s:.2f} x the model's operating-point shift", in_operating_points=True)
