"""Gearbox oil drag beside an alternator and an enrichment, and an effect outside the library (issue 30).

Drag has no signal that shows its fuel by itself; beside the two effects that have one (V x I, lambda) their
evidence range lets them take its fuel. It must be found with an interval holding its truth, or named not
separable with a joint interval holding the pair's. The simulator's late post-injection (catalyst heating's
fuel without torque, no signal of its own, no candidate) must be flagged, with how far the readings moved.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.helpers.residual_matrix import BESIDE

from postproc.residual.candidates import LIBRARY
from postproc.residual.loop import close_loop
from postproc.residual.thresholds import MAX_LOOKALIKE, LoopOptions
from postproc.residual.window import PROBE
from postproc.results.derive import loop_facts
from postproc.run import analyse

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


def test_drag_whose_gain_comes_from_the_window_alone_is_withdrawn(beside):
    """Seed 1, 25 degC: drag's cold-ATF history (largest early) takes the post-injection's fuel. Split at the
    catalyst-heating window (residual/lookalike.py), it takes far more there than its own signal puts there at what
    the rest of the phase gives it, and the bins outside the window do not reject its absence: not added (issue 30)."""
    loop = beside["post_injection_25C"]["loop"]
    assert loop["outside_library_flagged"] is True and DRAG not in loop["added_effects"]
    drag = loop["candidates"][DRAG]
    assert drag["status"] == "not added" and "its gain came from the window" in drag["reason"]
    inside, predicted, statistic = (float(v) for v in re.findall(r"[-+]?\d+\.\d+", drag["reason"])[:3])
    assert inside > 3.0 * predicted > 0.0 and statistic > MAX_LOOKALIKE
    assert f"{DRAG}: {drag['reason']}" in loop["notes"]


def test_drag_held_outside_the_window_is_named_not_separable_from_the_outside_effect(beside):
    """Seed 2, 25 degC: drag's fuel in the window again does not follow its signal, but the bins outside the window
    still hold some of it: it stays, named not separable from the outside effect with the pair's sum, and its interval
    holds what those bins give it; no narrow number anywhere it is printed."""
    loop = beside["post_injection_25C_seed2"]["loop"]
    assert loop["outside_library_flagged"] is True and DRAG in loop["added_effects"]
    (drag,) = [e for e in loop["effects"] if e["name"] == DRAG]
    shape = drag["window_shape"]
    assert shape["lookalike"] is True and shape["statistic"] > MAX_LOOKALIKE
    assert shape["inside_pct"] > 3.0 * shape["predicted_pct"] > 0.0
    assert drag["separable"] is False and drag["not_separable_from"] == PROBE
    lo, hi = drag["share_interval_pct"]
    assert lo <= drag["share_pct"] <= hi and hi - lo > 4.0 * drag["share_sigma_pct"]
    assert drag["joint_interval_pct"][0] <= drag["joint_share_pct"] <= drag["joint_interval_pct"][1]
    assert any(n.startswith(f"{DRAG} and {PROBE} not separable") for n in loop["notes"])


def test_the_window_check_is_the_difference_and_leaves_drag_found_beside_an_effect_with_evidence(beside):
    """The same facts closed with the split test off put drag back with a narrow share (the look-alike of issue 30);
    where drag is present (beside an alternator or an enrichment, no effect outside the library) its fuel follows its
    signal at the window, well below the bar."""
    o = analyse(beside["post_injection_25C"]["path"])
    off = close_loop(loop_facts(o.analysis, o.derived), LoopOptions(max_lookalike=float("inf")))
    (drag,) = [e for e in off.added if e.candidate.name == DRAG]
    assert drag.share_pct > 1.0 and drag.separability is not None and drag.separability.partner != PROBE
    for name in ("drag_alternator_10C", "drag_enrichment_-7C"):
        (present,) = [e for e in beside[name]["loop"]["effects"] if e["name"] == DRAG]
        assert present["window_shape"]["lookalike"] is False and present["window_shape"]["statistic"] < MAX_LOOKALIKE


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
