"""The outside-library flag judged against how open the run leaves the model (issue 30), not a fixed bar.

A thin engine file (i and UA only, as ``bench_external.py --engine-variant ua-i`` keeps) leaves the model's
readings wider open: what is left drifts with a shape no reading pins down and the readings move further, though
nothing is outside the library. The flag must stay off there, and the full file's verdicts must not move. Yet an
effect outside the library must still be flagged with that file: the readings take its fuel into their rows, but
not where they would put it (residual/window.py: the catalyst-heating window's probe beside them).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import tomlkit

from postproc.config import AnalysisConfig
from postproc.engine_file import DEFAULT_ENGINE
from postproc.report.residual import section
from postproc.residual.separable import LACK_Z, LACKS_PARTNER
from postproc.residual.thresholds import MAX_DRIFT, MAX_MOVE, MAX_WINDOW
from postproc.run import analyse

# what the ua-i variant drops (benchmarks/bench_external.py UA_I_DROPPED): i and UA stay
DROPPED = (("friction", "viscosity_exponent_sigma"), ("friction", "dyno_alternatives"),
           ("heat", "ua_fuel_g_per_s"), ("heat", "wall"))


@pytest.fixture(scope="module")
def thin_engine(tmp_path_factory: pytest.TempPathFactory):
    doc = tomlkit.parse(DEFAULT_ENGINE.read_text())
    for table, key in DROPPED:
        if key in doc.get(table, {}):
            del doc[table][key]
    path = tmp_path_factory.mktemp("thin") / "engine-ua-i.toml"
    path.write_text(tomlkit.dumps(doc))
    return path


@pytest.mark.parametrize("config", ("seed1_25C", "seed1_10C"))
def test_a_thin_engine_file_without_an_outside_effect_is_not_flagged(matrix, thin_engine, config):
    outcome = analyse(matrix[(config, "none")]["path"], AnalysisConfig(engine_path=thin_engine))
    r = outcome.residual
    assert r.lack_sigma_g > 0.0  # the file lacks UA's operating point and the ridge readings
    # what is left does stray from white noise (the old bar, in noise units alone, flagged it) ...
    assert replace(r, lack_sigma_g=0.0).drift > MAX_DRIFT
    # ... but not beyond what the file's lacks leave open, and the readings stay inside Table 1's intervals
    assert r.drift < MAX_DRIFT and r.absorbed_move < MAX_MOVE
    assert r.window is not None and r.window.statistic < MAX_WINDOW  # nothing in the catalyst-heating window
    assert r.outside_library is False and r.summary()["outside_library_flagged"] is False
    assert r.summary()["added_effects"] == matrix[(config, "none")]["loop"]["added_effects"] == []
    assert f"{r.window.statistic:.1f} x the bins' noise (bar {MAX_WINDOW:g})" in section(outcome)  # the report says it


def test_the_move_is_judged_against_table_1s_own_intervals(matrix_analysis):
    """absorbed_move: the readings' summed move over the quadrature of Table 1's 95 % half-widths (summary.json's
    interval_pct); the full file lacks nothing, so the drift is in noise units alone."""
    o = matrix_analysis("seed1_25C", "none")
    r = o.residual
    half = np.array([0.5 * (hi - lo) for lo, hi in o.derived.intervals_pct.values()])
    assert r.absorbed_move == pytest.approx(abs(r.absorbed_pct) / np.sqrt(np.sum(half ** 2)), rel=1e-9)
    assert 0.0 < r.absorbed_move < MAX_MOVE
    assert r.lack_sigma_g == 0.0
    assert r.summary()["absorbed_move"] == pytest.approx(r.absorbed_move, abs=1e-4)


def test_a_thin_engine_file_flags_the_fuel_its_readings_take_while_the_ecu_heats_the_catalyst(beside, thin_engine):
    """The simulator's post-injection (1.5 pt, the first 90 s, no signal of its own) with the ua-i file: the readings
    take it (lubricant through the class's i) without moving beyond Table 1's intervals or leaving a drift, but what
    they leave is where they would not put it, the catalyst-heating window: flagged by that alone."""
    run = beside["post_injection_10C"]
    r = analyse(run["path"], AnalysisConfig(engine_path=thin_engine)).residual
    assert r.lack_sigma_g > 0.0
    assert r.absorbed_move < MAX_MOVE and r.drift < MAX_DRIFT  # the earlier evidence alone: not flagged
    assert r.window is not None and r.window.statistic > MAX_WINDOW and 60.0 < r.window.seconds < 120.0
    assert 0.3 < r.window.share_pct < run["truth"]["post_injection"]  # a part; the readings took the rest
    assert r.outside_library and r.unexplained
    (note,) = [n for n in r.notes if "absorbed by the model's readings" in n]
    assert "while the ECU heats the catalyst" in note and f"{r.window.statistic:.1f} x the bins' noise" in note
    s = r.summary()
    assert s["outside_library_flagged"] is True and s["window_statistic"] == pytest.approx(r.window.statistic, abs=1e-4)


def test_with_a_full_file_the_window_is_measured_but_not_judged(matrix_analysis):
    """A file that lacks nothing pins the readings: what they cannot take shows in the drift, and the model's own
    floor in the window would inflate the probe's statistic (up to 12.4 on the simulator's runs without an effect)."""
    r = matrix_analysis("seed1_25C", "none").residual
    assert r.lack_sigma_g == 0.0 and r.window is not None
    assert not r.window_fires and replace(r, max_window=-1.0).window_fires is False


def _drag_named_with_the_lacks(path, thin_engine, truth_pt: float) -> None:
    o = analyse(path, AnalysisConfig(engine_path=thin_engine))
    r = o.residual
    open_pct = LACK_Z * r.lack_sigma_g / o.analysis.bags.hot_g * 100.0
    assert open_pct > 2.0  # the ua-i file leaves several pt open
    profiled = [e for e in r.added if e.separability is not None]
    assert [e.candidate.name for e in profiled] == ["gearbox_oil_drag"]  # present or not, it enters here
    (drag,) = profiled
    assert drag.share_pct < open_pct
    entry = drag.pair_entry()
    lo, hi = entry["share_interval_pct"]
    assert lo <= 0.0 <= hi and entry["not_separable_from"] == LACKS_PARTNER
    assert entry["lacks_open_pct"] == pytest.approx(open_pct, abs=1e-3)
    assert f"not told from {LACKS_PARTNER} ({open_pct:.2f} pt open)" in drag.share_text()
    assert any(n.startswith("gearbox_oil_drag not told from what the engine file lacks") for n in r.notes)
    assert lo <= truth_pt <= hi


def test_with_a_thin_file_a_drag_where_there_is_none_reaches_zero_named_with_the_lacks(matrix, thin_engine):
    """The ua-i file's class defaults misfit in shapes gearbox drag can fill: at seed 2, 25 degC it entered where
    there is none, with an interval that held no 0. Within what the lacks leave open on the cumulative excess,
    its interval reaches 0 and it is named with them (residual/separable.py: held_by_lacks)."""
    run = matrix[("seed2_25C", "none")]
    _drag_named_with_the_lacks(run["path"], thin_engine, run["truth"].get("gearbox_oil_drag", 0.0))


def test_with_a_thin_file_a_true_drag_is_named_with_the_lacks_its_interval_holding_its_truth(beside, thin_engine):
    run = beside["drag_alternator_10C"]
    assert run["truth"]["gearbox_oil_drag"] > 1.0
    _drag_named_with_the_lacks(run["path"], thin_engine, run["truth"]["gearbox_oil_drag"])


def test_with_the_full_file_no_share_is_named_with_lacks(beside):
    entry = next(e for e in beside["drag_alternator_10C"]["loop"]["effects"] if e["name"] == "gearbox_oil_drag")
    assert "share_interval_pct" in entry and "lacks_open_pct" not in entry  # profiled, and the file lacks nothing
    assert entry.get("not_separable_from") != LACKS_PARTNER
