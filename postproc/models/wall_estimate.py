"""The cylinder-wall temperature of eq. 10, estimated where no head thermocouple reads.

Eq. 10 on the coolant misses what the walls do: while the engine warms they store much
of the heat the fuel gives them, and in the hot phase they run further above the
coolant than in the cold one, so the coolant's cold-hot difference understates the
walls'. One thermal node fixes most of it:

    dT_w/dt = a P_fuel + d (T_w,hot - T_w) - b (T_w - T_coolant) - c (T_w - T_oil)

with P_fuel the measured fuel power (the ECU's fuel scaled to the bag, times LHV) and
a, b, c, d per unit of the walls' heat capacity, fitted by ``postproc fit-friction`` on a
dyno warm-up with a head thermocouple (engine file ``[heat.wall]``). The d term is eq. 10's
own premise: walls below their hot temperature T_w,hot draw UA (T_w,hot - T_w) more from the
gas, and that heat goes wholly into them, where a P_fuel would give them only the share a hot
engine's walls take of the fuel that pays for it. Without it the node lags the cold walls
(1.4-2.1 K on the simulator's cold tests) and eq. 10 on it reads 0.1-0.5 pt high; the dyno's
fuel varies through the warm-up mainly by that draw, yet its steady part keeps the two terms
apart. The walls start at the coolant's temperature (after a soak they have settled together).
"""

from __future__ import annotations

import numpy as np

from postproc.engine_file import WallNode

J_PER_KJ = 1e3
G_PER_KG = 1e3


def wall_degc(node: WallNode, fuel_power_w: np.ndarray, coolant_degc: np.ndarray, oil_degc: np.ndarray,
              dt_s: float, start_degc: float | None = None) -> np.ndarray:
    """The node's temperature at the end of each row, from ``start_degc`` (default: the coolant's);
    explicit Euler, since the node's time constant (~20 s) is far longer than a row."""
    a, b, c, d = node.heat_k_per_kj / J_PER_KJ, node.to_coolant_per_s, node.to_oil_per_s, node.cold_draw_per_s
    drive = a * np.nan_to_num(fuel_power_w) + b * coolant_degc + c * oil_degc + d * node.hot_wall_degc
    keep = 1.0 - (b + c + d) * dt_s
    out = np.empty(coolant_degc.size)
    t = float(coolant_degc[0] if start_degc is None else start_degc)
    for k, u in enumerate((drive * dt_s).tolist()):  # a recursion: no numpy form without scipy
        t = keep * t + u
        out[k] = t
    return out


def fit_wall_node(wall_degc_measured: np.ndarray, fuel_power_w: np.ndarray, coolant_degc: np.ndarray,
                  oil_degc: np.ndarray, dt_s: float, hot_wall_degc: float) -> tuple[WallNode, float]:
    """a, b, c, d by least squares on the measured wall's rate of change (a dyno warm-up with a head
    thermocouple; ``hot_wall_degc`` its hot end's wall), and the RMS (K) by which the node then follows
    the measured wall."""
    rate = np.gradient(wall_degc_measured, dt_s)
    design = np.column_stack([fuel_power_w / J_PER_KJ, hot_wall_degc - wall_degc_measured,
                              -(wall_degc_measured - coolant_degc), -(wall_degc_measured - oil_degc)])
    (a, d, b, c), *_ = np.linalg.lstsq(design, rate, rcond=None)
    node = WallNode(float(max(a, 0.0)), float(max(b, 0.0)), float(max(c, 0.0)), float(max(d, 0.0)),
                    float(hot_wall_degc))
    followed = wall_degc(node, fuel_power_w, coolant_degc, oil_degc, dt_s, float(wall_degc_measured[0]))
    return node, float(np.sqrt(np.mean((followed - wall_degc_measured) ** 2)))
