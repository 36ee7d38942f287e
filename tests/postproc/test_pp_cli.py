"""The commands as a test engineer runs them: real subprocesses, files on disk, one-line errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from coldphase import testsheet
from coldphase.errors import EXIT_BAD_INPUT, EXIT_DATA
from postproc.cli import main
from postproc.models.cold_phase import EFFECTS


def _postproc(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "postproc.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def report_dir(ftp_runs, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("report")
    done = _postproc("report", str(ftp_runs[35.0]), "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "model +" in done.stderr and "wrote" in done.stderr
    # stderr is a pipe: the progress as plain lines (the first state at once), no carriage-return updates
    assert "\r" not in done.stderr and re.search(r"^\S.* +\d+ %$", done.stderr, re.MULTILINE)
    return out


def test_a_second_report_into_the_same_folder_needs_force(report_dir: Path, ftp_runs):
    before = (report_dir / "summary.json").read_bytes()
    done = _postproc("report", str(ftp_runs[35.0]), "--out", str(report_dir))
    assert done.returncode == 3 and done.stderr.count("\n") == 1 and "give --force" in done.stderr
    assert (report_dir / "summary.json").read_bytes() == before


def test_report_writes_a_self_contained_page(report_dir: Path):
    html = (report_dir / "report.html").read_text()
    assert "<script" not in html and "<link" not in html
    assert not re.search(r"""(src|href)=["']?(https?:|//|file:)""", html)  # nothing fetched: readable offline
    assert html.count("data:image/png;base64,") == 5  # the four of the paper's analysis and the residual loop's
    for heading in ("Table 1", "Fig. 7", "Fig. 8", "Cold against hot", "Phases", "Data quality"):
        assert heading in html
    for row in ("Measurement bag", "Hot simulation adjusted", "+ lubricant", "+ catalyst ignition",
                "+ catalyst evvt", "+ engine hardware"):
        assert row in html


def test_summary_json_has_the_documented_keys_and_adds_up(report_dir: Path, ftp_runs, truth_of):
    summary = json.loads((report_dir / "summary.json").read_text())
    for role in ("cold", "hot"):
        assert {"start_s", "end_s", "distance_km"} <= summary["phases"][role].keys()
    increase = summary["increase_pct"]
    assert set(EFFECTS) | {"model_total", "measured"} <= increase.keys()
    assert sum(increase[e] for e in EFFECTS) == pytest.approx(increase["model_total"], abs=1e-3)
    bags = truth_of(ftp_runs[35.0])["bags"]
    assert increase["measured"] == pytest.approx((bags["phase1_fuel_g"] / bags["phase3_fuel_g"] - 1) * 100, abs=1e-3)
    assert len(summary["per_distance"]) == 6
    for row in summary["per_distance"]:
        assert {"distance_km", "lubricant_pct", "catalyst_ignition_pct", "catalyst_evvt_pct", "engine_hardware_pct",
                "total_pct"} <= row.keys()
    assert summary["phases"]["hot"]["start_s"] == pytest.approx(1969.0, abs=0.01)


def test_csvs_hold_the_aligned_phases(report_dir: Path):
    cold = pd.read_csv(report_dir / "cold_phase.csv")
    hot = pd.read_csv(report_dir / "hot_phase.csv")
    effects = pd.read_csv(report_dir / "effects.csv")
    assert len(cold) == len(hot) == len(effects) == 5050  # 505 s at 10 Hz, row k = k/10 s into each phase
    assert (cold["time_in_phase_s"] == hot["time_in_phase_s"]).all()
    assert {"EMS_EngSpeed", "TC_Ch1_OilSump", "EMS_CoolantTemp", "spark_retard_deg", "distance_km"} <= set(cold)
    assert cold["TC_Ch1_OilSump"].iloc[0] < hot["TC_Ch1_OilSump"].iloc[0] - 30  # cold start is cold
    summary = json.loads((report_dir / "summary.json").read_text())
    assert effects["model_total_cum_pct"].iloc[-1] == pytest.approx(summary["increase_pct"]["model_total"], abs=1e-3)


def test_missing_run_is_one_line_and_exit_3(tmp_path: Path):
    done = _postproc("report", str(tmp_path / "nope.mcap"), "--out", str(tmp_path / "out"))
    assert done.returncode == EXIT_BAD_INPUT
    assert done.stderr.count("\n") == 1 and "no such file" in done.stderr and "Traceback" not in done.stderr


def test_run_without_bags_is_a_data_error(ftp_runs, tmp_path: Path, capsys):
    run = tmp_path / "nobags.mcap"
    run.write_bytes(ftp_runs[25.0].read_bytes())
    testsheet.sidecar_path(run).write_text('[test]\ncycle = "FTP-75"\n')  # the sidecar wins over the embedded copy
    assert main(["report", str(run), "--out", str(tmp_path / "out"), "--quiet"]) == EXIT_DATA
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "[bags]" in err


@pytest.mark.parametrize("make, message", [
    (lambda p: p.write_text("not an mcap at all"), "mcap"),
    (lambda p: p.with_suffix(".csv").write_text("a,b\n"), "unknown run-file type"),
])
def test_bad_run_files_in_process(tmp_path: Path, capsys, make, message):
    path = tmp_path / "bad.mcap"
    make(path)
    target = path if path.exists() else path.with_suffix(".csv")
    assert main(["report", str(target), "--out", str(tmp_path / "out"), "--quiet"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err.lower() and "Traceback" not in err


def test_bad_engine_file_and_bad_options(ftp_runs, tmp_path: Path, capsys):
    engine = tmp_path / "engine.toml"
    engine.write_text("[engine]\nname = 'x'\n")
    assert main(["report", str(ftp_runs[25.0]), "--out", str(tmp_path), "--engine", str(engine), "--quiet"]) == 3
    assert "missing [fuel]" in capsys.readouterr().err
    assert main(["report", str(ftp_runs[25.0]), "--out", str(tmp_path), "--viscosity-exponent", "2"]) == 3
    assert "between 0 and 1" in capsys.readouterr().err
    assert main(["report", str(ftp_runs[25.0]), "--out", str(tmp_path), "--viscous-fraction", "1.5"]) == 3
    assert "--viscous-fraction must be between 0 and 1" in capsys.readouterr().err


@pytest.mark.parametrize("ua", ["nan", "inf", "1e300"])
def test_a_ua_override_that_is_no_number_of_w_per_k_is_one_line(ftp_runs, tmp_path: Path, capsys, ua):
    """The command-line sweep: NaN was taken unsaid (a RuntimeWarning), inf and 1e300 were tracebacks."""
    assert main(["report", str(ftp_runs[25.0]), "--out", str(tmp_path), "--ua", ua, "--quiet"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == "postproc: error: --ua must be between 0 and 10000 W/K\n"
    assert not (tmp_path / "summary.json").exists()


@pytest.mark.parametrize(("line", "edited", "message"), [
    ("phase1_fuel_g = ", "phase1_fuel_g = inf", "[bags] phase1_fuel_g must be a positive number of grams (at most "
     "100000), got inf"),  # an OverflowError's traceback
    ("phase1_fuel_g = ", "phase1_fuel_g = 1e300", "[bags] phase1_fuel_g must be a positive number of grams"),
    ("lhv_mj_per_kg = ", "lhv_mj_per_kg = 0", "[fuel] lhv_mj_per_kg must be a number in 10..60, got 0"),  # unsaid
    ("density_kg_per_l = ", 'density_kg_per_l = "heavy"', "[fuel] density_kg_per_l must be a number in 0.5..1.2"),
])
def test_a_test_sheet_bag_or_fuel_out_of_bounds_is_one_line(ftp_runs, tmp_path: Path, capsys, line, edited, message):
    run = tmp_path / "run.mcap"
    run.write_bytes(ftp_runs[25.0].read_bytes())
    text = testsheet.sidecar_path(ftp_runs[25.0]).read_text()
    lines = [edited if x.startswith(line) else x for x in text.splitlines()]
    assert lines != text.splitlines()
    testsheet.sidecar_path(run).write_text("\n".join(lines) + "\n")
    assert main(["report", str(run), "--out", str(tmp_path / "out"), "--quiet"]) == EXIT_DATA
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_validating_a_run_against_itself_is_refused(ftp_runs, tmp_path: Path, capsys):
    """Its catalyst rows were set against a difference of 0 unsaid."""
    run = str(ftp_runs[25.0])
    assert main(["report", run, "--out", str(tmp_path), "--validate-against", run, "--quiet"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith(f"postproc: error: --validate-against {run} is the run itself")


def test_overrides_change_only_their_effect(ftp_runs, analysis_of):
    base = analysis_of(ftp_runs[25.0]).derived.shares_pct
    no_walls = analysis_of(ftp_runs[25.0], ua_w_per_k=0.0).derived.shares_pct
    assert no_walls["engine_hardware"] == 0.0
    for e in ("lubricant", "catalyst_ignition", "catalyst_evvt"):
        assert no_walls[e] == pytest.approx(base[e])
    stiffer = analysis_of(ftp_runs[25.0], viscosity_exponent=0.30).derived.shares_pct
    assert stiffer["lubricant"] > base["lubricant"] and stiffer["engine_hardware"] == base["engine_hardware"]
    half = analysis_of(ftp_runs[25.0], viscous_fraction=0.5).derived.shares_pct  # only half of hot friction is viscous
    assert 0.0 < half["lubricant"] < base["lubricant"] and half["engine_hardware"] == base["engine_hardware"]
