"""An engine file with only what a lab has (displacement, fuel, UA): each missing quantity a named class default,
listed in the report, its spread in the intervals, which still hold the simulator's truth."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coldphase.errors import EXIT_BAD_INPUT, BadInputError
from postproc import engine_defaults
from postproc.engine_file import DEFAULT_ENGINE, load_engine
from tests.helpers.engine_text import without_tables

SHARES = ("lubricant", "catalyst_ignition", "catalyst_evvt", "engine_hardware", "operating_points")
LAB_LACKS = ("fuel_map", "full_load", "friction", "friction.oil", "friction.film", "spark", "valves")


@pytest.fixture(scope="module")
def minimal(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("lab") / "lab_engine.toml"
    path.write_text(without_tables(DEFAULT_ENGINE.read_text(), *LAB_LACKS))
    return path


def test_the_class_defaults_are_the_documented_curves(minimal):
    engine = load_engine(minimal)
    rpm, fmep = engine.friction.fmep_speed_rpm, engine.friction.fmep_hot_bar
    assert fmep[rpm == 1600][0] == pytest.approx((97 + 24 + 12.8) / 100)  # Barnes-Moss at 1600 rpm: 133.8 kPa
    assert engine.spark.eta_loss(np.array([20.0]))[0] == pytest.approx((20 / 60) ** 2)
    assert engine.friction.viscosity_exponent == 0.25
    assert 1.96 * engine.friction.viscosity_exponent_sigma == pytest.approx(0.055, abs=1e-3)
    assert np.isnan(engine.valves.evo_hot_deg) and engine.fuel.fuel_map is None
    assert [f.split(":")[0] for f in engine.provenance.fallbacks] == [
        "no [friction] fmep_hot_bar", "no [friction] reference_oil_degc", "no [friction] viscosity_exponent",
        "no [spark] sweep", "no [valves] evo_hot_deg", "no [fuel_map]", "no [full_load]"]
    assert [name for name, _ in engine.provenance.assumed] == ["assumed FMEP x0.75", "assumed FMEP x1.25",
                                                    "assumed spark loss x0.7", "assumed spark loss x1.4"]
    shipped = load_engine(DEFAULT_ENGINE).provenance
    assert shipped.fallbacks == () and shipped.assumed == ()


def test_a_lab_engine_file_names_each_fallback_and_its_intervals_hold_the_truth(ftp_runs, analysis_of, truth_of,
                                                                                 minimal):
    from postproc.report.summary import summary

    run = ftp_runs[25.0]
    full, lab, truth = analysis_of(run), analysis_of(run, minimal), truth_of(run)["share_pct"]
    for share in SHARES:
        lo, hi = lab.derived.intervals_pct[share]
        assert lo <= truth[share] <= hi, share
    widths = {k: (np.diff(lab.derived.intervals_pct[k])[0], np.diff(full.derived.intervals_pct[k])[0])
              for k in SHARES}
    # the assumed FMEP and i: in quadrature with the other terms since the intervals are weighted (issue 30)
    assert widths["lubricant"][0] > 1.1 * widths["lubricant"][1]
    assert widths["catalyst_ignition"][0] > 5 * widths["catalyst_ignition"][1]  # the assumed spark curve
    # the hot EVO from the hot phase: the EVVT share as with the engine file's
    evvt = full.derived.shares_pct["catalyst_evvt"]
    assert lab.derived.shares_pct["catalyst_evvt"] == pytest.approx(evvt, abs=0.1)
    shipped_evo = load_engine(DEFAULT_ENGINE).valves.evo_hot_deg
    assert lab.analysis.engine.valves.evo_hot_deg == pytest.approx(shipped_evo, abs=1.0)
    fallbacks = summary(lab)["model"]["engine_fallbacks"]
    assert len(fallbacks) == 7 and engine_defaults.SPARK_SENTENCE in fallbacks
    assert sum(n.startswith("engine file lab_engine.toml: no ") for n in lab.analysis.notes) == 7


def test_the_report_command_says_what_it_assumed(ftp_runs, minimal, tmp_path):
    import json

    out = tmp_path / "report"
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "report", str(ftp_runs[25.0]),
                           "--engine", str(minimal), "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    model = json.loads((out / "summary.json").read_text())["model"]
    assert model["hot_map"]["automatic"] is True and model["hot_map"]["stabilised_rows"] > 0
    assert len(model["engine_fallbacks"]) == 7
    page = (out / "report.html").read_text()
    assert "Barnes-Moss" in page and "no [fuel_map]" in page


def test_a_half_given_curve_is_one_line(tmp_path, ftp_runs):
    path = tmp_path / "half.toml"
    path.write_text(without_tables(DEFAULT_ENGINE.read_text(), "spark") + "[spark]\nretard_deg = [0, 10, 20]\n")
    with pytest.raises(BadInputError, match="spark: missing eta_loss"):
        load_engine(path)
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "report", str(ftp_runs[25.0]), "--engine", str(path),
                           "--out", str(tmp_path / "report"), "--quiet"], capture_output=True, text=True, timeout=120)
    assert done.returncode == EXIT_BAD_INPUT and done.stderr.count("\n") == 1 and "missing eta_loss" in done.stderr
    assert not (tmp_path / "report" / "summary.json").exists()
