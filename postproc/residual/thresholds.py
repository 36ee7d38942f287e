"""The residual loop's bars, in a module that imports nothing heavy (the CLI shows them in --help)."""

from __future__ import annotations

from dataclasses import dataclass

MIN_GAIN = 0.5  # share of the out-of-sample error a candidate must remove to enter
MAX_RMS_PCT = 1.0  # a residual inside both is within the paper's model's own accuracy and the bags'
MAX_FINAL_PCT = 1.5


@dataclass(frozen=True)
class LoopOptions:
    """The bars one run of the loop is held to (``postproc residual`` sets them, the report takes these)."""

    min_gain: float = MIN_GAIN
    max_rms_pct: float = MAX_RMS_PCT
    max_final_pct: float = MAX_FINAL_PCT
