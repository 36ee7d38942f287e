"""The 10 s bins the residual loop scores on, their folds and the jackknife's blocks.

Scoring works on the fuel of 10 s bins: what is left of a bin's noise no longer grows with
its length. Out-of-sample error is cross-validation over the bins dealt round-robin into
five folds: an effect that lasts only the first 20 s of idle (raised idle on a warm day)
still lands in two folds, where 50 s blocks would put all of it in one and leave the other
folds blind to it. The uncertainty of a coefficient is the delete-one-block jackknife over
ten contiguous blocks, which holds where the curve's errors are correlated and the textbook
covariance does not.
"""

from __future__ import annotations

import numpy as np

BIN_S = 10.0
FOLDS = 5
JACKKNIFE_BLOCKS = 10


def bin_starts(n_rows: int, dt_s: float) -> np.ndarray:
    """First row of each BIN_S bin (the last bin may be shorter)."""
    return np.arange(0, n_rows, max(int(round(BIN_S / dt_s)), 1))


def bin_grams(flow_g_s: np.ndarray, dt_s: float) -> np.ndarray:
    """Fuel of each BIN_S bin, g."""
    return np.add.reduceat(flow_g_s, bin_starts(flow_g_s.size, dt_s)) * dt_s


def fold_of_bins(n_bins: int) -> np.ndarray:
    return np.arange(n_bins) % FOLDS
