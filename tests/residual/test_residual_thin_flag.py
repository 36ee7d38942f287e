"""The outside-library flag judged against how open the run leaves the model (issue 30), not a fixed bar.

A thin engine file (i and UA only, as ``bench_external.py --engine-variant ua-i`` keeps) leaves the model's
readings wider open: what is left drifts with a shape no reading pins down and the readings move further, though
nothing is outside the library. The flag must stay off there, and the full file's verdicts must not move.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import tomlkit

from postproc.config import AnalysisConfig
from postproc.engine_file import DEFAULT_ENGINE
from postproc.residual.thresholds import MAX_DRIFT, MAX_MOVE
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
    assert r.outside_library is False and r.summary()["outside_library_flagged"] is False
    assert r.summary()["added_effects"] == matrix[(config, "none")]["loop"]["added_effects"] == []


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
