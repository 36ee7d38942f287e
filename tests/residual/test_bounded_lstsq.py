"""The residual loop's bounded least squares (postproc/residual/bounded_lstsq.py) against scipy's lsq_linear.

Both solve min |A x - b| within box bounds. The answer is checked by what defines it, not only by agreement:
the Karush-Kuhn-Tucker conditions (a free variable has no pull, a variable on a bound is pulled outward or not
at all), and a cost no higher than lsq_linear's. On the loop's own systems (a simulated FTP-75's 86 fits)
lsq_linear's BVLS once stops at a cost 2e-5 above the optimum; where it reaches the optimum, the two agree.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from postproc.residual import joint
from postproc.residual.bounded_lstsq import bounded_lstsq


def _cost(a: np.ndarray, b: np.ndarray, x: np.ndarray) -> float:
    return float(np.sum((a @ x - b) ** 2))


def _assert_optimal(a: np.ndarray, b: np.ndarray, low: np.ndarray, high: np.ndarray, x: np.ndarray) -> None:
    assert np.all(x >= low) and np.all(x <= high)
    pull = a.T @ (b - a @ x)
    scale = np.abs(a.T @ b).max()
    at_low, at_high = np.isclose(x, low, rtol=0, atol=1e-12), np.isclose(x, high, rtol=0, atol=1e-12)
    free = ~at_low & ~at_high
    assert np.all(np.abs(pull[free]) <= 1e-8 * scale)
    assert np.all(pull[at_low & ~at_high] <= 1e-8 * scale)
    assert np.all(pull[at_high & ~at_low] >= -1e-8 * scale)


def _random_system(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    rows, cols = int(rng.integers(8, 200)), int(rng.integers(1, 16))
    a = rng.normal(size=(rows, cols)) @ np.diag(rng.uniform(0.01, 10.0, cols))
    truth = rng.normal(scale=2.0, size=cols)
    b = a @ truth + rng.normal(scale=rng.uniform(0.01, 3.0), size=rows)
    low = np.where(rng.random(cols) < 0.2, -np.inf, rng.uniform(-2.0, 0.5, cols))
    high = np.where(rng.random(cols) < 0.2, np.inf, low + rng.uniform(0.0, 3.0, cols))
    high = np.where(np.isinf(low), rng.uniform(-1.0, 1.0, cols), high)
    return a, b, low, high


@pytest.mark.parametrize("seed", range(200))
def test_the_optimum_of_random_boxes_and_lsq_linears_where_it_reaches_it(seed: int) -> None:
    a, b, low, high = _random_system(np.random.default_rng(seed))
    mine = bounded_lstsq(a, b, low, high)
    _assert_optimal(a, b, low, high, mine)
    ref = lsq_linear(a, b, bounds=(low, high), method="bvls").x
    assert _cost(a, b, mine) <= _cost(a, b, ref) * (1 + 1e-12) + 1e-12
    if _cost(a, b, ref) <= _cost(a, b, mine) * (1 + 1e-9):  # scipy at the optimum too: the same point
        assert mine == pytest.approx(ref, rel=1e-6, abs=1e-8 * max(1.0, np.abs(ref).max()))


def test_inside_the_bounds_it_is_the_plain_least_squares() -> None:
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(50, 4)), rng.normal(size=50)
    plain = np.linalg.lstsq(a, b, rcond=None)[0]
    assert np.array_equal(bounded_lstsq(a, b, np.full(4, -1e3), np.full(4, 1e3)), plain)


def test_a_known_answer_a_variable_pinned_to_each_bound() -> None:
    """Identity design: the answer is b clipped into the box, variable by variable."""
    b = np.array([-5.0, 0.3, 7.0, 2.0])
    low, high = np.array([-1.0, 0.0, 0.0, 2.0]), np.array([1.0, 1.0, 5.0, 2.0])
    assert bounded_lstsq(np.eye(4), b, low, high) == pytest.approx([-1.0, 0.3, 5.0, 2.0], abs=1e-12)


def test_the_loops_weights_sum_to_one_and_sit_in_their_box(residual_systems: list) -> None:
    """On the loop's own systems (two simulated FTP-75s' fits, as joint.solve builds them)."""
    for x, y, low, high, n_mix in residual_systems:
        row = np.zeros((1, x.shape[1]))
        row[0, :n_mix] = joint.SUM_WEIGHT
        a, b = np.vstack([x, row]), np.concatenate([y, [joint.SUM_WEIGHT]])
        mine = joint.solve(x, y, low, high, n_mix)
        _assert_optimal(a, b, low, high, mine)
        assert mine[:n_mix].sum() == pytest.approx(1.0, abs=1e-3)
        ref = lsq_linear(a, b, bounds=(low, high), method="bvls").x
        assert _cost(a, b, mine) <= _cost(a, b, ref) * (1 + 1e-12)


@pytest.fixture(scope="module")
def residual_systems(matrix: dict) -> list:
    """Every (x, y, low, high, n_mix) the residual loop solves on two simulated FTP-75s of the residual matrix
    (one without an undeclared effect, one with an alternator's recharge at 10 degC)."""
    import postproc.run

    seen: list = []
    solve = joint.solve

    def recording(x: np.ndarray, y: np.ndarray, low: np.ndarray, high: np.ndarray, n_mix: int) -> np.ndarray:
        seen.append((x.copy(), y.copy(), low.copy(), high.copy(), n_mix))
        return solve(x, y, low, high, n_mix)

    with pytest.MonkeyPatch.context() as patch:
        for module in ("joint", "separable", "lookalike", "window"):
            patch.setattr(f"postproc.residual.{module}.solve", recording)
        for run in (("seed1_25C", "none"), ("seed1_10C", "alternator_recharge")):
            postproc.run.analyse(matrix[run]["path"])
    assert len(seen) > 40
    return seen


def test_a_system_the_step_limit_stops_is_a_data_error_the_loop_reports(monkeypatch: pytest.MonkeyPatch) -> None:
    """residual_or_error turns a DataError into the loop's one line (run.py): never a traceback of a report."""
    from coldphase.errors import DataError
    from postproc.residual import bounded_lstsq as module

    monkeypatch.setattr(module, "MAX_STEPS_PER_COLUMN", 0)
    with pytest.raises(DataError, match="no optimum"):
        bounded_lstsq(np.eye(2), np.array([5.0, -5.0]), np.zeros(2), np.ones(2))
