"""The residual loop's bars, in a module that imports nothing heavy (the CLI shows them in --help)."""

from __future__ import annotations

from dataclasses import dataclass

ADD_BAR = 0.2  # share of the held-out error one more effect must remove to enter the joint fit: between the gains
#                absent (<= 0.00) and present (>= 0.36) candidates get on the simulator (seeds 1-3,
#                benchmarks/calibrate_joint_bar.py); never set on the external set, which only validates it
MAX_RMS_PCT = 1.0  # a residual inside both is within the paper's model's own accuracy and the bags'
MAX_FINAL_PCT = 1.5
MAX_DRIFT = 1.2  # residual/result.py's drift of what is left (a CUSUM in units of its noise); the readings' move
MAX_ABSORBED_PCT = 2.0  # beyond the central one, pt of the cold excess: beyond either, the loop says an effect
#                        outside the library may be present. Calibrated on the simulator's 72 runs without such an
#                        effect (benchmarks/bench_residual_matrix.py: drift <= 1.02, |move| <= 1.54 pt; with
#                        post_injection, 1.3-1.6 pt, drift 1.25-2.45), the way ADD_BAR was; never on the external set


@dataclass(frozen=True)
class LoopOptions:
    """The bars one run of the loop is held to (``postproc residual`` sets them, the report takes these)."""

    min_gain: float = ADD_BAR
    max_rms_pct: float = MAX_RMS_PCT
    max_final_pct: float = MAX_FINAL_PCT
    max_absorbed_pct: float = MAX_ABSORBED_PCT
    max_drift: float = MAX_DRIFT
