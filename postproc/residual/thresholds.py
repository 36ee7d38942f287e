"""The residual loop's bars, in a module that imports nothing heavy (the CLI shows them in --help)."""

from __future__ import annotations

MIN_GAIN = 0.5  # share of the out-of-sample error a candidate must remove to enter
MAX_RMS_PCT = 1.0  # a residual inside both is within the paper's model's own accuracy and the bags'
MAX_FINAL_PCT = 1.5
