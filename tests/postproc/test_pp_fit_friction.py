"""`postproc fit-friction` on simulated dyno warm-ups at i = 0.22."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from coldphase.errors import DataError
from postproc.fits.fit_friction import fit_friction

TRUE_EXPONENT, TRUE_UA = 0.22, 140.0


def test_joint_fit_with_a_wall_thermocouple_recovers_i_and_ua(dyno_plain: Path):
    fit = fit_friction(dyno_plain)   # auto: the head thermocouple, since it reads
    assert fit.wall_channel == "TC_Ch2"
    assert fit.viscosity_exponent == pytest.approx(TRUE_EXPONENT, abs=0.015)
    assert abs(fit.viscosity_exponent - TRUE_EXPONENT) < 2 * fit.sigma
    assert fit.ua_w_per_k == pytest.approx(TRUE_UA, rel=0.05)
    assert abs(fit.ua_w_per_k - TRUE_UA) < 2 * fit.ua_sigma_w_per_k
    assert (fit.speed_rpm, fit.torque_nm) == (2000.0, 60.0)
    # a fit that gives the warming walls to friction is far off: what the joint fit is for
    assert fit.naive_exponent > 0.5


def test_coolant_only_fit_is_biased_high_and_says_why(dyno_plain: Path):
    """The simulated walls keep warming (with the oil) after the thermostat holds the coolant; eq. 10 on
    the coolant cannot see it, so part of the wall heating still reads as friction."""
    fit = fit_friction(dyno_plain, wall_channel="EMS_CoolantTemp")
    assert fit.wall_channel == "EMS_CoolantTemp"
    assert TRUE_EXPONENT < fit.viscosity_exponent < fit.naive_exponent
    assert any("biases i high" in note for note in fit.notes)


def test_cli_prints_the_fit_and_writes_json(dyno_plain: Path, tmp_path: Path):
    out = tmp_path / "fit.json"
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "fit-friction", str(dyno_plain),
                           "--json", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "i  = 0.2" in done.stdout and "UA = 1" in done.stdout and "naive i" in done.stdout
    fit = json.loads(out.read_text())
    assert fit["viscosity_exponent"] == pytest.approx(TRUE_EXPONENT, abs=0.015)


def test_a_drive_cycle_is_no_dyno_warm_up(ftp_runs):
    with pytest.raises(DataError, match="steady"):
        fit_friction(ftp_runs[25.0])



def test_a_fit_beyond_its_physical_bounds_is_no_result(runs_dir: Path, tmp_path: Path):
    """An engine whose friction falls with the oil as (nu/nu_hot)^0.75, beyond any SI engine's: the fit
    stops at the bound 0.50, keeps what the data asked for, says what that implies, and exits 5 with
    nothing to paste into the engine file."""
    run = runs_dir / "dyno_075.mcap"
    subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "dyno", "--viscosity-exponent", "0.75",
                    "--out", str(run), "--quiet"], check=True, capture_output=True, timeout=120)
    out = tmp_path / "fit.json"
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "fit-friction", str(run), "--json", str(out),
                           "--quiet"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 5, done.stderr
    assert done.stderr.count("\n") == 1 and "physical bound" in done.stderr
    assert "AT ITS UPPER BOUND, not a result" in done.stdout
    fit = json.loads(out.read_text())
    assert fit["viscosity_exponent"] == 0.50 and fit["at_bound"] == {"viscosity_exponent": "upper"}
    assert fit["unbounded_exponent"] == pytest.approx(0.75, abs=0.05) and not fit["is_result"]
    assert 0.0 <= fit["ua_w_per_k"] <= 1000.0
    assert any("upper bound 0.5" in note and "not a result" in note for note in fit["notes"])
