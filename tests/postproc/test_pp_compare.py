"""``postproc compare``: repeats of one test are found equal, a catalyst-heating calibration change is found in
the catalyst row, within its interval of the simulator's true difference."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from coldphase.errors import EXIT_BAD_INPUT
from daq.sim.output import write_run
from daq.sim.params import EngineParams, VehicleModel
from daq.sim.simulator import SimConfig, simulate
from postproc.compare.result import Group, differences, distance_differences
from postproc.compare.samples import from_analysis
from postproc.compare.stats import REAL, SAME, estimate
from postproc.models.cold_phase import EFFECTS


@pytest.fixture(scope="module")
def repeat(runs_dir: Path) -> Path:
    path = runs_dir / "ftp_25c_seed2.mcap"
    write_run(simulate(SimConfig(ambient_degc=25.0, seed=2)), path)
    return path


@pytest.fixture(scope="module")
def retarded_less(runs_dir: Path) -> Path:
    path = runs_dir / "ftp_25c_retard12.mcap"
    model = VehicleModel(engine=replace(EngineParams(), cat_heat_retard_deg=12.0))
    write_run(simulate(SimConfig(ambient_degc=25.0, seed=1, model=model)), path)
    return path


def _groups(analysis_of, *paths: Path) -> list[Group]:
    return [Group(p.name, [from_analysis(analysis_of(p))]) for p in paths]


def test_two_repeats_differ_in_no_effect(ftp_runs, repeat, analysis_of):
    base, other = _groups(analysis_of, ftp_runs[25.0], repeat)
    diffs = differences(base, other)
    assert {k: d.verdict for k, d in diffs.items() if k in EFFECTS} == dict.fromkeys(EFFECTS, SAME)
    for row in distance_differences(base, other).values():
        assert all(d.verdict == SAME for d in row.values())


def test_a_catalyst_heating_retard_change_is_found_in_the_catalyst_row_and_within_its_interval_of_the_truth(
        ftp_runs, retarded_less, analysis_of, truth_of):
    base, other = _groups(analysis_of, ftp_runs[25.0], retarded_less)
    diffs = differences(base, other)
    changed = [e for e in EFFECTS if diffs[e].verdict == REAL]
    assert changed == ["catalyst_ignition"]
    true = truth_of(retarded_less)["share_pct"]["catalyst_ignition"] - truth_of(ftp_runs[25.0])["share_pct"][
        "catalyst_ignition"]
    assert true < -2.0  # 23 -> 12 deg retard: most of the ignition share goes
    assert abs(diffs["catalyst_ignition"].value - true) <= diffs["catalyst_ignition"].halfwidth
    assert diffs["measured"].verdict == REAL and diffs["measured"].value < 0


def test_a_group_of_repeats_adds_its_spread():
    single = estimate([3.0], [0.1], "catalyst_ignition")
    group = estimate([2.9, 3.0, 3.1], [0.1, 0.1, 0.1], "catalyst_ignition")
    assert single.spread_hw == 0.0 and group.mean == pytest.approx(3.0)
    assert group.spread_hw == pytest.approx(4.303 * 0.1 / 3 ** 0.5, rel=1e-3)  # t(0.975, 2) s / sqrt(n)
    assert group.halfwidth > single.halfwidth
    measured = estimate([17.0, 17.0], [], "measured")
    assert measured.bag_hw == pytest.approx(1.96 * 0.3 * 2 ** 0.5 * 1.17 / 2 ** 0.5, rel=1e-6)


def test_the_command_writes_its_page_and_verdicts(ftp_runs, repeat, tmp_path):
    out = tmp_path / "cmp"
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "compare", str(ftp_runs[25.0]), str(repeat),
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    (comparison,) = summary["comparisons"]
    assert summary["cycle"] == "ftp75" and not [k for k in comparison["changed"] if k in EFFECTS]
    assert set(comparison["effects"]) >= set(EFFECTS) and "5 km" in comparison["per_distance"]
    assert "Did the change move the cold penalty?" in (out / "compare.html").read_text()
    one = subprocess.run([sys.executable, "-m", "postproc.cli", "compare", str(repeat), "--out", str(out)],
                         capture_output=True, text=True, timeout=60)
    assert one.returncode == EXIT_BAD_INPUT and len(one.stderr.strip().splitlines()) == 1
