"""Alternator recharge: after a cold crank the alternator puts back what the starter took.

Extra electrical power V I_cold - V I_hot (EMS_BatteryVoltage, EMS_AlternatorCurrent)
is a crank load of that power over eta_alt; at the hot operating points it costs the
hot map's increment for the torque P / (eta_alt omega). The coefficient is 1/eta_alt,
bounded by a claw-pole alternator's efficiency of 0.4..0.8 (Bosch Automotive Handbook,
9th ed., alternators); linear in it about eta_alt = 0.6.
"""

from __future__ import annotations

import math

import numpy as np

from postproc.residual.candidates.base import Candidate, PhasePair

VOLTAGE, CURRENT = "EMS_BatteryVoltage", "EMS_AlternatorCurrent"
ETA_NOMINAL = 0.6
RAD_PER_S_PER_RPM = math.pi / 30.0


def signature(pair: PhasePair) -> np.ndarray:
    (v_cold, v_hot), (i_cold, i_hot) = pair.both(VOLTAGE), pair.both(CURRENT)
    electrical_w = v_cold * i_cold - v_hot * i_hot
    omega = np.maximum(pair.hot_speed_rpm, 300.0) * RAD_PER_S_PER_RPM
    per_unit_nm = electrical_w / omega  # crank torque at 1/eta_alt = 1
    return pair.crank_torque_fuel_g_s(per_unit_nm / ETA_NOMINAL) * ETA_NOMINAL


def _reading(k: float, sigma: float) -> str:
    return f"eta_alt = {1.0 / k:.2f} +- {sigma / k ** 2:.2f}"


CANDIDATE = Candidate(
    name="alternator_recharge", label="alternator recharge", coefficient="1/eta_alt [-]", bounds=(1.0 / 0.8, 1.0 / 0.4),
    physics="(V I_cold - V I_hot) / eta_alt as crank torque on the hot map", signals=(VOLTAGE, CURRENT),
    signature=signature, reading=_reading, evidence_bounds=(1.0 / 0.8, 1.0 / 0.4))
