"""benchmarks/bench_external.py on two runs of the independent engine (issue 22), where the data exist.

The data are not part of the repository (users do not have them): ``<repo>/../shared/data/external``
or ``$COLDPHASE_EXTERNAL_DATA``; without them the test is skipped with the reason.
"""

from __future__ import annotations

import json
import sys

import pytest

from tests.helpers.benchmarks import load_benchmark
from tests.helpers.paths import REPO

bench = load_benchmark("bench_external")

DATA = bench.data_dir()
pytestmark = pytest.mark.skipif(not (DATA / "engine.json").exists(),
                                reason=f"no external data at {DATA} (set {bench.ENV} to its folder)")


@pytest.fixture(scope="module")
def result(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("external") / "bench.json"
    assert bench.main(["--runs", "ext_01,ext_03", "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_the_dyno_warm_up_fits_through_the_bench_channel_map(result):
    fit = result["fit"]
    assert fit["is_result"]  # i and UA inside their physical bounds
    assert fit["oil_degc"][0] < 40 < 80 < fit["oil_degc"][1]  # degC: the map's units held
    # the warm-up cannot tell film from sump: several readings are kept, i and UA moving against each other
    alts = sorted(fit["alternatives"], key=lambda a: a["viscosity_exponent"])
    assert len(alts) >= 2 and alts[0]["ua_w_per_k"] > alts[-1]["ua_w_per_k"]


def test_intervals_hold_the_independent_engines_truth(result):
    rows = [r for run in result["runs"] for r in run["rows"].values()]
    assert len(rows) == 10
    assert sum(r["covered"] for r in rows) >= 9


def test_lubricant_and_hardware_are_given_jointly_where_one_warm_up_cannot_split_them(result):
    for run in result["runs"]:
        joint = run["joint"]["lubricant+engine_hardware"]
        truth = run["rows"]["lubricant"]["truth"] + run["rows"]["engine_hardware"]["truth"]
        lo, hi = joint["interval"]
        assert lo <= truth <= hi
        assert not joint["separable"]
        # the sum is known better than either part
        widths = [run["rows"][k]["interval"][1] - run["rows"][k]["interval"][0]
                  for k in ("lubricant", "engine_hardware")]
        assert hi - lo < max(widths)


def test_the_report_names_the_warm_up_s_ridge_as_what_splits_lubricant_from_hardware_and_what_settles_it(result):
    """What leaves the two shares' intervals wide is the one warm-up's ridge; the report says so, with its cost and
    the measurement that resolves it (fit-friction keeps no ridge where the walls are a head thermocouple)."""
    for run in result["runs"]:
        ridge = next(r for r in run["open"] if "film weight" in r["open"])
        assert "head thermocouple" in ridge["settled_by"]
        widths = {k: run["rows"][k]["interval"][1] - run["rows"][k]["interval"][0]
                  for k in ("lubricant", "engine_hardware")}
        for share, width in widths.items():
            assert 0.3 * width < ridge["width_pt"][share] <= width, (share, ridge)
            assert ridge["width_pt"][share] == max(r["width_pt"].get(share, 0.0) for r in run["open"])


def test_the_residual_loop_adds_no_absent_effect(result):
    assert all(not run["residual"]["false"] for run in result["runs"])


def test_postproc_channels_lists_the_dyno_files_channels_resolved():
    """The bench's own names, each under the contract name the map gives it; what a report would miss named."""
    import subprocess

    done = subprocess.run([sys.executable, "-m", "postproc.cli", "channels", str(DATA / "dyno_warmup.mf4"),
                           "--channels", str(REPO / "docs" / "channels" / "dyno-bench.toml"), "--json"],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
    listed = json.loads(done.stdout)
    resolved = {r["channel"]: r["contract"] for r in listed["channels"]}
    assert resolved["EngineSpeed"] == "EMS_EngSpeed" and resolved["OilTemp"] == "TC_Ch1_OilSump"
    assert resolved["FuelMassFlow"] == "InjFuelMassFlow" and resolved["EngineTorque"] == "EMS_EngTorqueAct"
    assert "ESP_VehicleSpeed" in listed["missing"]  # a dyno warm-up drives no cycle
    assert not listed["map_unmatched"]


def test_each_paper_share_within_a_point_or_its_joint_interval_holds(result):
    """Issue 22's first bar, counted by the bench: within 1 pt of the truth, or not separable with the
    joint interval holding the pair's truth."""
    assert all(bench.paper_rows_met(run) == (4, 4) for run in result["runs"])


def test_the_loop_names_the_alternator_its_own_signals_show_and_closes_the_residual(result):
    """ext_03 has an alternator's recharge: V x I shows it, the joint fit sizes it within 1 pt or 25 % of its
    truth and leaves at most a third of the residual's RMS."""
    res = {run["run"]: run["residual"] for run in result["runs"]}["ext_03"]
    assert res["missed"] == [] and "alternator_recharge" in res["added"]
    found = res["found"]["alternator_recharge"]
    assert abs(found["share"] - found["truth"]) <= max(1.0, 0.25 * found["truth"])
    assert res["rms_after"] <= res["rms_before"] / 3.0


def test_the_calibration_table_holds_the_truth_at_95_percent_and_its_levels_nest(result):
    """Issue 30: 95 % intervals hold the truth in >= 90 % of share x run cases; the bench prints the table."""
    table = result["summary"]["calibration"]
    assert set(table) == {"50", "80", "95"}
    assert table["95"]["fraction"] >= 0.9
    assert table["50"]["fraction"] <= table["80"]["fraction"] <= table["95"]["fraction"]
    for share, width in table["95"]["mean_width_pt"].items():
        assert table["50"]["mean_width_pt"][share] < table["80"]["mean_width_pt"][share] < width, share
