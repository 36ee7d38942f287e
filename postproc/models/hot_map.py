"""The hot simulation: fuel from the hot steady-state map along measured operating points.

The paper runs the hot map along the drive's operating points and scales the result
to the hot bag (its 2.15 %); the scale is the map's bias on this car and this fuel, so
every later map-based increment is taken on the scaled ("adjusted") map too.
"""

from __future__ import annotations

import numpy as np

from coldphase.errors import DataError
from postproc.engine_file import FuelMap


def hot_fuel_g_s(fuel_map: FuelMap, speed_rpm: np.ndarray, torque_nm: np.ndarray,
                 fuelled_fraction: np.ndarray) -> np.ndarray:
    """Map fuel flow, zero while the fuel is cut or the engine is off (``fuelled_fraction`` 0..1)."""
    return fuel_map(speed_rpm, torque_nm) * fuelled_fraction


def bag_scale(simulated_g: float, bag_g: float) -> float:
    """Factor that brings the hot simulation onto the hot bag (the paper's 'hot simulation adjusted')."""
    if simulated_g <= 0:
        raise DataError("the hot simulation burns no fuel: no engine speed/torque in the hot phase?")
    return bag_g / simulated_g
