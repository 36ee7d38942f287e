"""Each optional effect shows in the signals a real car would show it in, and costs fuel."""

from __future__ import annotations

import pytest

from coldphase.errors import BadInputError
from daq.sim.vehicle.effects import EFFECTS, make_effects
from daq.sim.simulator import SimConfig, simulate


@pytest.fixture(scope="module")
def baseline():
    return simulate(SimConfig())


def cold_rows(run):
    return run.columns["segment"] == 0


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_effect_costs_fuel_in_the_cold_phase(baseline, name):
    run = simulate(SimConfig(effects=(name,)))
    extra = run.truth["increase_pct"] - baseline.truth["increase_pct"]
    assert 0.3 < extra < 6.0, f"{name} adds {extra:.2f} points"


def test_signatures_visible_in_signals(baseline):
    enr = simulate(SimConfig(effects=("cold_enrichment",))).columns
    assert enr["lambda_act"][cold_rows_of(enr)].min() < 0.95
    alt = simulate(SimConfig(effects=("alternator_recharge",))).columns
    assert alt["alternator_a"][cold_rows_of(alt)][:100].mean() > baseline.columns["alternator_a"][:100].mean() + 20
    idle = simulate(SimConfig(effects=("raised_idle",))).columns
    stopped = cold_rows_of(idle) & (idle["speed_mps"] < 0.01)
    assert idle["engine_rpm"][stopped][:100].mean() > 1000
    tcc = simulate(SimConfig(effects=("tcc_inhibit",))).columns
    rows = cold_rows_of(tcc) & (tcc["t_since_key_on_s"] < 200)
    base_rows = cold_rows_of(baseline.columns) & (baseline.columns["t_since_key_on_s"] < 200)
    assert (tcc["tcc_state"][rows] == 2).sum() < 0.5 * (baseline.columns["tcc_state"][base_rows] == 2).sum()


def cold_rows_of(columns):
    return columns["segment"] == 0


def test_unknown_effect_is_a_user_error():
    with pytest.raises(BadInputError, match="unknown effect"):
        make_effects(["wall_film_v2"])
