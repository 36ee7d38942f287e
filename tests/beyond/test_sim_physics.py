"""The simulated vehicle's richer physics (SimConfig.physics): each moves its own true share, truth stays additive."""

from __future__ import annotations

import subprocess
import sys

import pytest

from daq.sim.vehicle.engine import PHYSICS, Engine, expansion_work_fraction
from daq.sim.params import EngineParams

EXPECTED = {  # physics -> (share it moves, direction against the paper's engine)
    "film_temperature": ("lubricant", -1),       # the film is warmer than the sump: less viscous
    "partly_viscous_friction": ("lubricant", -1),  # only part of FMEP scales with viscosity
    "nonlinear_evo": ("catalyst_evvt", -1),      # little expansion work is left near BDC
    "cold_mbt_shift": ("catalyst_ignition", +1),  # true retard from a cold MBT is larger than the ECU's
}


def test_physics_off_is_the_paper_engine_exactly():
    plain, named = Engine(EngineParams()), Engine(EngineParams(), ())
    for rpm, oil, metal in ((800.0, 20.0, 40.0), (2500.0, 60.0, 90.0)):
        assert named.friction_nm(rpm, oil, metal) == plain.friction_nm(rpm, oil)
    assert named.evo_kept(12.0) == Engine.eta_evo(12.0) == 1.0 - 12.0 / 180.0
    assert named.mbt_cold_shift_deg(20.0) == 0.0


def test_richer_friction_is_the_hot_map_at_the_reference():
    p = EngineParams()
    rich = Engine(p, ("film_temperature", "partly_viscous_friction"))
    for rpm in (1000.0, 3000.0):
        assert rich.friction_nm(rpm, p.fmep_reference_oil_degc, p.wall_reference_degc) == pytest.approx(
            rich.hot_friction_nm(rpm), rel=1e-12)


def test_polytropic_evo_loss_is_smaller_than_the_linear_near_bdc():
    kept = Engine(EngineParams(), ("nonlinear_evo",)).evo_kept(12.0)
    assert 1.0 - 12.0 / 180.0 < kept < 1.0
    assert expansion_work_fraction(180.0, 10.5, 1.3) == pytest.approx(1.0)


@pytest.mark.parametrize("name", PHYSICS)
def test_each_physics_moves_its_share_and_truth_adds_up(sim_run, truth_of, name):
    base, rich = truth_of(sim_run()), truth_of(sim_run(physics=(name,)))
    share, direction = EXPECTED[name]
    assert direction * (rich["share_pct"][share] - base["share_pct"][share]) > 0.3
    assert sum(rich["share_pct"].values()) == pytest.approx(rich["increase_pct"], abs=1e-9)
    assert rich["physics_on"] == [name] and "physics_on" not in base


def test_unknown_physics_is_one_clear_error_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--physics", "warp_drive",
                           "--out", str(tmp_path / "x.mcap")], capture_output=True, text=True, timeout=60)
    assert done.returncode != 0
    assert done.stderr.strip().splitlines() == [
        f"daq: error: unknown physics 'warp_drive'; known: {', '.join(PHYSICS)}"]
