"""Eq. 10 on a cylinder-head thermocouple: the hardware share the coolant misses because the walls lead it.

The simulated lab keeps its dyno head thermocouple on TC_Ch2 for the drive (``head_thermocouple``).
With eq. 10 on the coolant (the paper) the hardware share reads ~0.9 point below the simulator's
truth; on the head it lands within 0.25 point. Wiring the thermocouple changes nothing unless
it is chosen, and choosing it where none reads is one line and exit 5.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from daq.sim.characterization import characterization_toml
from daq.sim.engine import PHYSICS
from postproc.models.cold_phase import EFFECTS

RICH = {"friction_temperature": "film", "evo_loss": "polytropic"}


@pytest.mark.parametrize("physics", [(), PHYSICS], ids=["paper physics", "rich physics"])
def test_the_head_thermocouple_brings_the_hardware_share_onto_the_truth(sim_run, analysis_of, truth_of,
                                                                        tmp_path_factory, physics):
    run = sim_run(head_thermocouple=True, physics=physics)
    kw = {}
    if physics:
        engine = tmp_path_factory.mktemp("engine") / "engine_rich.toml"
        engine.write_text(characterization_toml(physics=PHYSICS))
        kw = {"engine_path": engine, **RICH}
    truth = truth_of(run)["share_pct"]["engine_hardware"]
    on_coolant = analysis_of(run, **kw).shares_pct()["engine_hardware"]
    on_head = analysis_of(run, wall_temperature="head", **kw)
    assert truth - on_coolant > 0.6  # the paper's form: the walls lead the coolant
    assert on_head.shares_pct()["engine_hardware"] == pytest.approx(truth, abs=0.25)
    lo, hi = on_head.intervals_pct()["engine_hardware"]
    assert lo <= truth <= hi and lo <= on_coolant  # the other wall temperature is inside the interval
    assert on_head.alternatives["engine_hardware"] == pytest.approx(
        {"coolant": on_coolant, "head": on_head.shares_pct()["engine_hardware"]})
    rows = [r.label for r in on_head.beyond_rows()]
    assert "engine hardware with wall temperature = coolant (side by side)" in rows


def test_a_wired_thermocouple_changes_nothing_unless_chosen(sim_run, analysis_of):
    plain = analysis_of(sim_run()).shares_pct()
    wired = analysis_of(sim_run(head_thermocouple=True)).shares_pct()
    assert {e: wired[e] for e in EFFECTS} == {e: plain[e] for e in EFFECTS}


def test_the_head_without_a_head_thermocouple_is_one_line_and_exit_5(sim_run, tmp_path):
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "report", str(sim_run()), "--out",
                           str(tmp_path / "report"), "--wall-temperature", "head", "--quiet"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 5, done.stderr
    assert done.stderr.count("\n") == 1 and "no head thermocouple (TC_Ch2)" in done.stderr
    assert not (tmp_path / "report" / "summary.json").exists()
