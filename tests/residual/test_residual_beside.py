"""Gearbox oil drag beside an alternator and an enrichment, and an effect outside the library (issue 30).

Drag has no signal that shows its fuel by itself; beside the two effects that have one (V x I, lambda) their
evidence range lets them take its fuel. It must be found with an interval holding its truth, or named not
separable with a joint interval holding the pair's. The simulator's late post-injection (catalyst heating's
fuel without torque, no signal of its own, no candidate) must be flagged, with how far the readings moved.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.residual_matrix import BESIDE

from postproc.residual.candidates import LIBRARY

DRAG = "gearbox_oil_drag"


@pytest.mark.parametrize("name", ("drag_alternator_10C", "drag_enrichment_-7C"))
def test_drag_beside_an_effect_with_evidence_is_found_or_named_with_an_interval_holding_it(beside, name):
    run = beside[name]
    loop, truth = run["loop"], run["truth"]
    assert truth[DRAG] > 2.0  # the simulator's drag is there, and large
    assert set(loop["added_effects"]) == set(BESIDE[name][2])  # both, nothing else
    (drag,) = [e for e in loop["effects"] if e["name"] == DRAG]
    if drag["separable"]:
        lo, hi = drag["share_interval_pct"]
        assert lo <= truth[DRAG] <= hi
        assert drag["share_pct"] == pytest.approx(truth[DRAG], abs=1.5)
    else:
        lo, hi = drag["joint_interval_pct"]
        assert lo <= truth[DRAG] + truth[drag["not_separable_from"]] <= hi
    assert loop["outside_library_flagged"] is False


@pytest.mark.parametrize("name", ("post_injection_10C", "post_injection_-7C", "post_injection_25C"))
def test_an_effect_outside_the_library_is_flagged_with_how_far_the_readings_moved(beside, name):
    run = beside[name]
    loop = run["loop"]
    assert run["truth"]["post_injection"] >= 1.0
    assert loop["outside_library_flagged"] is True and loop["verdict"] == "unexplained"
    (note,) = [n for n in loop["notes"] if "absorbed by the model's readings" in n]
    assert note.startswith(f"{loop['absorbed_pct']:+.2f} pt absorbed by the model's readings: an effect outside the "
                           "library may be present")
    assert sum(loop["absorbed_terms_pct"].values()) == pytest.approx(loop["absorbed_pct"], abs=1e-3)
    assert loop["absorbed_where"] and all(" s (" in s and "rpm" in s for s in loop["absorbed_where"])


def test_drag_that_takes_the_outside_effects_fuel_is_no_narrow_number(beside):
    """At 25 degC drag's cold-ATF history (largest early) takes part of the post-injection's fuel. The run is flagged,
    so drag is profiled again beside the catalyst-heating window's probe (residual/window.py): its interval reaches
    zero and it is named not separable, with the pair's sum, never a narrow share (issue 30)."""
    loop = beside["post_injection_25C"]["loop"]
    assert loop["outside_library_flagged"] is True and DRAG in loop["added_effects"]
    (drag,) = [e for e in loop["effects"] if e["name"] == DRAG]
    lo, hi = drag["share_interval_pct"]
    assert drag["separable"] is False and lo == pytest.approx(0.0, abs=0.05) and lo <= drag["share_pct"] <= hi
    assert drag["joint_interval_pct"][0] <= drag["joint_share_pct"] <= drag["joint_interval_pct"][1]
    assert any(n.startswith(f"{DRAG} and {drag['not_separable_from']} not separable") for n in loop["notes"])


def test_the_outside_effect_is_no_candidate():
    assert "post_injection" not in {c.name for c in LIBRARY}


def test_the_post_injection_shows_in_no_recorded_signal_but_the_fuel():
    """Same drive, same operating points, temperatures, lambda, spark, currents: only the fuel (which the injectors
    and so InjFuelMassFlow count) is larger, in the first 90 s after the cold start."""
    from daq.sim.simulator import SimConfig, simulate

    base, post = (simulate(SimConfig(effects=e)).columns for e in ((), ("post_injection",)))
    for name in ("engine_rpm", "torque_nm", "lambda_act", "alternator_a", "coolant_degc", "oil_degc", "trans_oil_degc",
                 "tcc_state", "ign_act_deg", "evo_deg", "cat_heat", "speed_mps"):
        assert np.array_equal(base[name], post[name]), name
    extra = post["fuel_g_s"] - base["fuel_g_s"]
    cold = base["segment"] == 0
    late = cold & (base["t_since_key_on_s"] > 90.0)
    assert extra[cold & ~late].sum() > 0 and np.all(extra[late] == 0.0) and np.all(extra >= 0.0)
