"""The loop's parts on inputs with a known answer: the fit, the selection, the spans, the physics."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from coldphase.errors import DataError
from postproc.pipeline.analyse import with_residual
from postproc.report import residual as residual_html
from postproc.residual.candidates import converter, crankcase_vapour, gearbox_drag
from postproc.residual.fit import fit_curve, score
from postproc.residual.loop import close_loop
from postproc.residual.select import forward_select
from postproc.residual.shape import spans

RNG = np.random.default_rng(7)


def test_score_recovers_a_coefficient_and_beats_nothing_out_of_sample():
    x = RNG.uniform(0.5, 2.0, (51, 1))
    y = 0.8 * x[:, 0] + RNG.normal(0.0, 0.1, 51)
    s = score(x, y, np.array([0.0]), np.array([1.5]))
    assert s.coefficients[0] == pytest.approx(0.8, abs=0.05)
    assert s.cv_sse_g2 < 0.1 * np.sum(y ** 2) and not s.at_bound[0]
    pinned = score(x, 0.3 * x[:, 0], np.array([1.0]), np.array([2.0]))  # the data want less than physics allows
    assert pinned.coefficients[0] == pytest.approx(1.0) and pinned.at_bound[0]


def test_forward_selection_takes_the_right_one_and_leaves_noise_and_the_unphysical_out():
    true, noise = RNG.uniform(0, 1, 51), RNG.normal(0, 1, 51)
    y = 1.2 * true + RNG.normal(0, 0.05, 51)
    columns = {"true": true, "noise": noise, "small": true / 3.0}  # "small" would need 3.6, past its bound
    bounds = {"true": (0.0, 1.5), "noise": (0.0, 1.5), "small": (0.0, 1.5)}
    selection = forward_select(columns, bounds, y, min_gain=0.2)
    assert selection.chosen == ["true"]
    assert selection.score.coefficients[0] == pytest.approx(1.2, abs=0.05)
    first = {s.name: s for s in selection.steps if s.step == 1}
    assert first["small"].at_bound and not first["small"].accepted and first["noise"].gain < 0.2


def test_curve_fit_jackknife_is_a_real_spread():
    t = np.linspace(0, 1, 500)
    x = (1 - np.exp(-5 * t))[:, None]
    y = 0.9 * x[:, 0] + 0.02 * np.sin(20 * t)
    fit = fit_curve(x, y, np.array([0.0]), np.array([1.5]))
    assert fit.coefficients[0] == pytest.approx(0.9, abs=0.02)
    assert 0.0 < fit.sigma[0] < 0.05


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


def test_a_missing_signal_takes_its_candidate_out_and_the_residual_stays_unexplained(matrix_analysis):
    a = matrix_analysis("seed1_25C", "cold_enrichment")
    blind = replace(a, cold=a.cold.drop(columns="LambdaAct"), hot=a.hot.drop(columns="LambdaAct"))
    result = close_loop(blind)
    outcome = {o.candidate.name: o for o in result.outcomes}["cold_enrichment"]
    assert outcome.status == "not recorded" and "LambdaAct" in outcome.reason
    assert result.added == [] and result.unexplained
    assert result.shape and "0-" in result.shape[1]


def test_no_ecu_fuel_means_no_residual_in_one_sentence(matrix_analysis):
    a = replace(matrix_analysis("seed1_25C", "none"), cold_ecu=None)
    with pytest.raises(DataError, match="no ECU fuel signal"):
        close_loop(a)
    a = with_residual(a)  # what analyse() stores: no result, and why
    assert "No residual" in residual_html.section(a)
    assert "no ECU fuel signal" in residual_html.summary_entry(a)["error"]
