"""Cold-start enrichment: the ECU runs rich (LambdaAct < 1) while the ports and liners are cold.

At the same air, lambda injects 1/lambda times the stoichiometric fuel, so of the fuel the cold
phase burned, the share 1 - lambda_cold/lambda_hot is what running richer than the hot phase
cost; the excess leaves as CO and HC, which the bag's carbon balance counts (Heywood, Internal
Combustion Engine Fundamentals, 2nd ed., sec. 7.1). The fuel is the measured one (the ECU's
flow scaled to the bag): the paper's model misses the other cold effects, and the enrichment is
a share of all the fuel burned. Lambda shows it directly, so the coefficient is the reading's
accuracy: 1 when sensor and fuel signal are right. Rows outside a stoichiometric engine's
combustion range (LAMBDA_BURNING) are the overrun's fuel cut, where the sensor reads air.
"""

from __future__ import annotations

import numpy as np

from postproc.residual.candidates.base import Candidate, PhasePair

LAMBDA = "LambdaAct"
LAMBDA_BURNING = (0.6, 1.4)  # a homogeneous SI charge's rich and lean limits; beyond them no charge burns
# Where lambda shows the excess, the scale is at least 0.8: a wideband sensor reads lambda 0.8 to about +-0.01
# (Bosch LSU 4.9), +-6 % of the 0.2 excess, and the bags and the ECU flow's shape add a few %. It may reach the
# library's 1.5: a cold engine's fuel that leaves as unburned HC from the wall film is counted by the bag's carbon
# balance but read on the rich side only in part by the sensor, which sees mainly CO and H2.
EVIDENCE_BOUNDS = (0.8, 1.5)


def signature(pair: PhasePair) -> np.ndarray:
    lambda_cold, lambda_hot = pair.both(LAMBDA)
    low, high = LAMBDA_BURNING
    burning = (lambda_cold >= low) & (lambda_cold <= high) & (lambda_hot >= low) & (lambda_hot <= high)
    excess = np.where(burning, 1.0 - lambda_cold / np.where(burning, lambda_hot, 1.0), 0.0)
    return np.nan_to_num(pair.measured_cold_g_s) * excess


CANDIDATE = Candidate(
    name="cold_enrichment", label="cold-start enrichment", coefficient="scale on the lambda-shown excess [-]",
    bounds=(0.0, 1.5), physics="measured cold fuel x (1 - lambda_cold/lambda_hot): rich mixture at the same air",
    signals=(LAMBDA,), signature=signature, evidence_bounds=EVIDENCE_BOUNDS,
    reading=lambda v, s: f"{v:.2f} +- {s:.2f} x the fuel lambda shows beyond the hot phase's mixture")
