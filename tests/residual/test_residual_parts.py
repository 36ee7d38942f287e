"""The loop's parts on inputs with a known answer: the joint fit, the spans, the physics."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coldphase.errors import DataError
from postproc.run import residual_or_error
from postproc.report import residual as residual_html
from postproc.residual import joint
from postproc.residual.candidates import converter, crankcase_vapour, enrichment, gearbox_drag
from postproc.residual.loop import close_loop
from postproc.residual.shape import spans
from postproc.results.derive import outcome

RNG = np.random.default_rng(7)


def test_joint_solve_reads_the_model_as_a_mixture_and_recovers_the_effect_on_top():
    """Two readings of the model (weights summing to one) and one candidate: 0.3/0.7 and 1.2 come back."""
    readings = RNG.uniform(0.5, 2.0, (60, 2))
    effect = RNG.uniform(0.0, 1.0, 60)
    y = readings @ np.array([0.3, 0.7]) + 1.2 * effect + RNG.normal(0.0, 0.01, 60)
    x = np.column_stack([readings, effect])
    low, high = np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.5])
    c = joint.solve(x, y, low, high, n_mix=2)
    assert c[:2].sum() == pytest.approx(1.0, abs=1e-3)
    assert c[:2] == pytest.approx([0.3, 0.7], abs=0.03) and c[2] == pytest.approx(1.2, abs=0.03)
    # out of sample the effect earns its place; a column of noise does not
    with_effect = joint._cv(x, y, low, high, 2)
    without = joint._cv(readings, y, low[:2], high[:2], 2)
    noise = joint._cv(np.column_stack([x, RNG.normal(0, 1, 60)]), y, np.append(low, 0.0), np.append(high, 1.5), 2)
    assert 1.0 - with_effect / without > 0.5 and 1.0 - noise / with_effect < 0.2
    sigma = joint._jackknife(x, y + 0.02 * np.sin(np.arange(60)), low, high, 2)
    assert 0.0 < sigma[2] < 0.1


def test_enrichment_reads_the_excess_lambda_shows_and_not_the_fuel_cut():
    class _Lambda:
        measured_cold_g_s = np.full(4, 1.0)

        def both(self, name):  # burning rich, burning at 1, the cold phase in fuel cut, the hot one in fuel cut
            return np.array([0.8, 1.0, 2.5, 1.0]), np.array([1.0, 1.0, 1.0, 2.5])

    assert enrichment.signature(_Lambda()) == pytest.approx([0.2, 0.0, 0.0, 0.0])


def test_spans_find_a_bump_and_ignore_scatter():
    bins = RNG.normal(0.0, 0.02, 50)
    bins[3:9] += 0.4
    bins[30:33] -= 0.3
    (first, end, bump), (dip_first, dip_end, dip) = spans(bins)  # the smoothing widens each by a bin or so
    assert abs(first - 3) <= 1 and abs(end - 9) <= 1 and abs(dip_first - 30) <= 1 and abs(dip_end - 33) <= 1
    assert bump == pytest.approx(2.4, abs=0.15) and dip == pytest.approx(-0.9, abs=0.1)


def test_atf_viscosity_through_its_two_data_sheet_points():
    assert gearbox_drag.atf_viscosity_mm2_s(40.0) == pytest.approx(29.6, rel=0.01)
    assert gearbox_drag.atf_viscosity_mm2_s(100.0) == pytest.approx(6.0, rel=0.01)
    assert gearbox_drag.drag_ratio(np.array([80.0]))[0] == pytest.approx(1.0)


class _OilOnly:
    """What the vapour signature reads: the cold sump temperature and the cold ECU flow."""

    dt_s = 0.1

    def __init__(self, oil_degc: np.ndarray) -> None:
        self.oil, self.measured_cold_g_s = oil_degc, np.full(oil_degc.size, 0.5)

    def column(self, name: str, role: str) -> np.ndarray:
        return self.oil


def test_vapour_comes_off_once_over_the_window_and_the_bag_scaling_spreads_it():
    warm_up = np.linspace(25.0, 95.0, 4000)
    oil = np.concatenate([warm_up, warm_up[-1] - np.linspace(0.0, 30.0, 1000)])  # then it cools back into the window
    s = crankcase_vapour.signature(_OilOnly(oil))
    spread_per_s = 1.0 / (oil.size * 0.1)  # all of it released, spread in proportion to a constant ECU flow
    assert s.sum() * 0.1 == pytest.approx(0.0, abs=1e-9)
    assert (spread_per_s - s).sum() * 0.1 == pytest.approx(1.0)  # one gram per gram of the coefficient
    heart = (oil > 66.0) & (oil < 84.0) & (np.arange(oil.size) < 4000)
    assert np.all(s[heart] < 0.0)  # the ECU undercounts while it boils off
    assert np.allclose(s[4000:], spread_per_s)  # cooling back through the window releases nothing more


def test_lockup_map_is_read_off_the_hot_phase():
    gear = np.array([2, 3, 3, 3, 4, 4])
    speed = np.array([20.0, 27.0, 30.0, 45.0, 36.0, 50.0])
    locked = np.array([False, False, True, True, True, True])
    lockup = converter.lockup_speed_kmh(gear, speed, locked)
    assert set(lockup) == {3, 4}
    assert lockup[3] == pytest.approx(30.0, abs=0.2) and lockup[4] == pytest.approx(36.0, abs=0.2)


def test_a_missing_signal_takes_its_candidate_out_and_says_what_may_stand_for_it(matrix_facts):
    """Without LambdaAct the enrichment cannot be tested: its fuel stays unexplained, or a look-alike
    (transmission drag also fades as the engine warms) takes part of it, and the loop says so."""
    a = matrix_facts("seed1_25C", "cold_enrichment")
    blind = replace(a, cold=a.cold.drop(columns="LambdaAct"), hot=a.hot.drop(columns="LambdaAct"))
    result = close_loop(blind)
    outcome = {o.candidate.name: o for o in result.outcomes}["cold_enrichment"]
    assert outcome.status == "not recorded" and "LambdaAct" in outcome.reason
    if result.added:
        assert any(n.startswith("cold_enrichment could not be tested") and "may stand in part for it" in n
                   for n in result.notes)
    else:
        assert result.unexplained and result.shape and "0-" in result.shape[1]


def test_no_ecu_fuel_means_no_residual_in_one_sentence(matrix_analysis, matrix_facts):
    a = replace(matrix_facts("seed1_25C", "none"), cold_ecu=None)
    with pytest.raises(DataError, match="no ECU fuel signal"):
        close_loop(a)
    o = matrix_analysis("seed1_25C", "none")
    o = outcome(o.analysis, o.derived, residual_or_error(a))  # what analyse() assembles: no result, and why
    assert "No residual" in residual_html.section(o)
    assert "no ECU fuel signal" in residual_html.summary_entry(o)["error"]
