"""Least squares within bounds (min |A x - b| with low <= x <= high) by an active-set method.

Why by hand: scipy.optimize.lsq_linear(method="bvls") solves the same problem, but importing scipy.optimize
costs ~0.45 s of CPU (its ``__init__`` loads every solver, scipy.special and scipy.sparse with it), a quarter of
a report's 2 s (issue 28), for systems of a few hundred rows and at most ~15 columns. The method is Lawson and
Hanson's active set (Solving Least Squares Problems, 1974, ch. 23) with two bounds per variable, as Stark and
Parker's BVLS extends it: every step solves an unconstrained least squares on the free variables with numpy's
lstsq, so the answer is that of the final free set to lstsq's precision; tests/residual/test_bounded_lstsq.py
checks it against lsq_linear.
"""

from __future__ import annotations

import numpy as np

from coldphase.errors import DataError

ROUNDING = 64 * np.finfo(float).eps  # a pull within this many rounding units of A^T (b - A x) is no pull
MAX_STEPS_PER_COLUMN = 30  # each step frees or fixes one variable; far more than any system here needs


def bounded_lstsq(a: np.ndarray, b: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """x minimising |a x - b| within ``low <= x <= high`` (each bound finite or infinite, low <= high)."""
    x = np.linalg.lstsq(a, b, rcond=None)[0]
    if np.all((x >= low) & (x <= high)):
        return x
    side = np.where(x < low, -1, np.where(x > high, 1, 0))  # -1 held at low, +1 at high, 0 free
    x = np.clip(x, low, high)
    x = _step_into_bounds(a, b, x, side, low, high)
    for _ in range(MAX_STEPS_PER_COLUMN * a.shape[1]):
        pull = a.T @ (b - a @ x)  # minus half the gradient: where each variable would go
        tol = ROUNDING * (np.abs(a).T @ (np.abs(a) @ np.abs(x) + np.abs(b)))  # its rounding, column by column
        leaves = ((side == -1) & (pull > tol)) | ((side == 1) & (pull < -tol))
        if not leaves.any():
            return x
        freed = int(np.argmax(np.where(leaves, np.abs(pull), -np.inf)))
        side[freed] = 0
        x = _step_into_bounds(a, b, x, side, low, high)
    raise DataError(f"the residual loop's bounded least squares found no optimum in {MAX_STEPS_PER_COLUMN} steps "
                    f"a column ({a.shape[0]} x {a.shape[1]}): its columns may be nearly dependent")


def _step_into_bounds(a: np.ndarray, b: np.ndarray, x: np.ndarray, side: np.ndarray, low: np.ndarray,
                      high: np.ndarray) -> np.ndarray:
    """From a feasible x, the free variables' least squares with the others on their bounds; where it leaves
    the box, x moves toward it only as far as the first bound it meets, that variable is held there, and the
    free ones are solved again. Ends feasible, with the free variables at their least squares."""
    while (side == 0).any():
        free = side == 0
        target = np.linalg.lstsq(a[:, free], b - a[:, ~free] @ x[~free], rcond=None)[0]
        now, lo, hi = x[free], low[free], high[free]
        if np.all((target >= lo) & (target <= hi)):
            x[free] = target
            return x
        move = target - now
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(target < lo, (lo - now) / move, np.where(target > hi, (hi - now) / move, np.inf))
        fraction = float(np.clip(room.min(), 0.0, 1.0))
        x[free] = np.clip(now + fraction * move, lo, hi)
        index = np.flatnonzero(free)
        stopped = room <= fraction  # the variables that met their bound on this step, held there
        at_low, at_high = stopped & (target < lo), stopped & (target > hi)
        side[index[at_low]], x[index[at_low]] = -1, lo[at_low]
        side[index[at_high]], x[index[at_high]] = 1, hi[at_high]
    return x
