"""The loop on simulated runs with a known answer: which effect is in, how much it costs, what is left.

The issue's bar: each optional effect alone is named and nothing else, the residual RMS
drops to a third or less; no effect, nothing added and nothing flagged (the readings fitted all the
same: one verdict rule); the effect outside the library is flagged and unexplained, and whatever
entered without its own signals is said to maybe stand for it; on a second seed and a second ambient too.
"""

from __future__ import annotations

import re

import pytest

from tests.helpers.residual_matrix import CONFIGS, IN_LIBRARY, OUTSIDE

DIRECT_TRUTH = ("cold_enrichment", "alternator_recharge")  # the simulator keeps these as their own fuel stage


@pytest.mark.parametrize("effect", IN_LIBRARY)
@pytest.mark.parametrize("config", CONFIGS)
def test_each_effect_alone_is_named_and_cuts_the_rms_to_a_third(matrix, config, effect):
    loop = matrix[(config, effect)]["loop"]
    assert loop["added_effects"] == [effect]
    assert loop["rms_after_pct"] <= loop["rms_before_pct"] / 3.0
    assert loop["rms_before_pct"] > 1.0  # there was something to find: the effect is above the model's floor
    assert abs(loop["final_error_after_pct"]) < abs(loop["final_error_before_pct"]) / 2.0
    assert loop["unexplained"] is False


@pytest.mark.parametrize("config", CONFIGS)
def test_without_an_undeclared_effect_nothing_is_added(matrix, config):
    loop = matrix[(config, "none")]["loop"]
    assert loop["added_effects"] == []
    # the readings are fitted whether or not a candidate enters: what is left can only shrink
    assert loop["rms_after_pct"] < loop["rms_before_pct"] < 1.0
    assert loop["unexplained"] is False and loop["verdict"] == "explained"
    assert loop["outside_library_flagged"] is False and loop["absorbed_where"] == []
    # the four effects whose signals stay flat without them are not even in play
    assert {n for n, c in loop["candidates"].items() if c["status"] == "no signal"} == set(IN_LIBRARY)


@pytest.mark.parametrize("config", CONFIGS)
def test_an_effect_outside_the_library_is_flagged_and_nothing_with_evidence_is_forced(matrix, config):
    loop = matrix[(config, OUTSIDE)]["loop"]
    assert loop["unexplained"] is True and loop["outside_library_flagged"] is True
    assert set(loop["added_effects"]) <= {"gearbox_oil_drag"}  # no signal of the alternator or lambda shows it
    assert loop["rms_before_pct"] > 2.0
    assert any("an effect outside the library may be present" in n for n in loop["notes"])
    assert all(any(f"{name} entered without signals" in n for n in loop["notes"]) for name in loop["added_effects"])
    # the shape says when: the heater runs for the first minute after the cold start, and the span it leaves
    # begins there, whatever look-alike took part of it
    span = re.match(r"(\d+)-(\d+) s .*? gains (\d+\.\d+) pt", loop["shape"][1])
    assert span is not None, loop["shape"]
    start_s, end_s, gain_pct = int(span[1]), int(span[2]), float(span[3])
    assert start_s == 0 and 40 <= end_s <= 80 and gain_pct > 1.0
    assert "catalyst heating 100 % of the time" in loop["shape"][1]


@pytest.mark.parametrize("effect", DIRECT_TRUTH)
@pytest.mark.parametrize("config", CONFIGS)
def test_share_within_a_point_of_the_truth(matrix, config, effect):
    """The same bar as the paper's own effects against the truth (tests/postproc)."""
    run = matrix[(config, effect)]
    (found,) = run["loop"]["effects"]
    assert found["share_pct"] == pytest.approx(run["truth"][effect], abs=1.0)
    assert found["share_sigma_pct"] > 0.0


@pytest.mark.parametrize("config", CONFIGS)
def test_alternator_efficiency_reads_near_the_simulated_one(matrix, config):
    """The simulated alternator converts at 0.55; the fit's 1/eta_alt, read back, lands within 3 sigma."""
    (found,) = matrix[(config, "alternator_recharge")]["loop"]["effects"]
    eta, eta_sigma = 1.0 / found["coefficient"], found["sigma"] / found["coefficient"] ** 2
    assert abs(eta - 0.55) < max(3.0 * eta_sigma, 0.05)
    assert 0.4 <= eta <= 0.8


@pytest.mark.parametrize("effect", ("tcc_inhibit", "raised_idle"))
@pytest.mark.parametrize("config", CONFIGS)
def test_operating_point_shifts_come_out_near_the_map(matrix, config, effect):
    """Converter slip and raised idle are the model's own map at the cold phase's points: coefficient ~1."""
    (found,) = matrix[(config, effect)]["loop"]["effects"]
    assert 0.7 < found["coefficient"] < 1.35
