"""The sweep on a 2-worker LocalCluster gives each run's report numbers, a failing run becomes a row,
and worker memory stays that of one run."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from postproc.batch.runner import BatchResult, run_batch
from postproc.batch.runs import find_runs
from postproc.batch.schema import CANDIDATES, DISTANCE_SHARES, SHARES, distance_column
from postproc.batch.store import ResultStore
from postproc.batch.task import BatchOptions
from postproc.cli import main
from postproc.results.analysis import DISTANCES_KM

PEAK_RSS_LIMIT_MB = 800.0  # one run's analysis peaks at ~440 MB in a worker
PEAK_GROWTH_LIMIT = 1.4  # levels off after a few runs (benchmarks/bench_batch.py checks 25 a worker)


@pytest.fixture(scope="module")
def batch(sweep, client, tmp_path_factory) -> tuple[BatchResult, dict[str, dict[str, Any]]]:
    """The sweep plus a damaged .mf4, a run whose test.toml has no bags and one without its test.toml."""
    extra = tmp_path_factory.mktemp("batch_extra")
    (extra / "damaged.mf4").write_bytes(sweep[0].read_bytes()[:200_000])
    shutil.copy(sweep[1], extra / "no_bags.mf4")
    (extra / "no_bags.test.toml").write_text('[test]\ncycle = "FTP-75"\nambient_degC = -1.0\n')
    shutil.copy(sweep[3], extra / "no_sidecar.mf4")  # its test metadata is embedded in the file
    runs = find_runs([str(sweep[0].parent.parent / "**" / "*.mf4"), str(extra / "*.mf4")])
    result = run_batch(client, runs, ResultStore(tmp_path_factory.mktemp("batch_out"), BatchOptions()),
                       BatchOptions())
    return result, {Path(row["run"]).name: row for row in result.table.to_pylist()}


def test_every_run_is_one_row_and_the_failures_say_why(batch, sweep):
    result, rows = batch
    assert result.table.num_rows == len(rows) == len(sweep) + 3
    assert result.analysed == len(sweep) + 3 and result.resumed == 0
    assert sorted(name for name, row in rows.items() if row["status"] == "ok") == sorted(
        [p.name for p in sweep] + ["no_sidecar.mf4"])
    damaged, no_bags = rows["damaged.mf4"], rows["no_bags.mf4"]
    assert damaged["status"] == no_bags["status"] == "error"
    assert "damaged.mf4" in damaged["error"] and damaged["error_kind"] in ("BadInputError", "DataError")
    assert no_bags["error_kind"] == "DataError" and "no [bags]" in no_bags["error"]
    assert no_bags["ambient_degc"] == -1.0  # a failed run keeps what its metadata says
    assert damaged["measured_pct"] is None and damaged["lubricant_pct_1km"] is None


def test_a_run_without_its_sidecar_uses_the_embedded_metadata(batch, sweep):
    _, rows = batch
    alone, original = rows["no_sidecar.mf4"], rows[sweep[3].name]
    for key in ("ambient_degc", "vehicle", "test_effects", "seed", "measured_pct", "lubricant_pct_2km"):
        assert alone[key] == original[key], key


def test_rows_hold_the_report_numbers_of_each_run_alone(batch, reports):
    _, rows = batch
    for path, report in reports.items():
        row = rows[path.name]
        assert row["status"] == "ok" and row["run"] == str(path)
        assert set(report["increase_pct"]) <= set(SHARES), "a share the table has no column for"
        for share in SHARES:
            assert row[f"{share}_pct"] == report["increase_pct"].get(share), (path.name, share)
        for km, entry in zip(DISTANCES_KM, report["per_distance"]):
            assert entry["distance_km"] == km
            for share in DISTANCE_SHARES:
                assert row[distance_column(share, km)] == entry[f"{share}_pct"], (path.name, share, km)
        for role in ("cold", "hot"):
            for key in ("start_s", "end_s", "distance_km", "schedule_correlation", "outside_tolerance_s"):
                assert row[f"{role}_{key}"] == report["phases"][role][key]
        assert (row["bag_cold_g"], row["bag_hot_g"]) == (report["bags_g"]["cold"], report["bags_g"]["hot"])
        assert row["hot_scale"] == report["model"]["hot_scale"]
        assert row["dq_notes"] == report["data_quality"]["notes"]
        residual = report["residual"]
        assert row["residual_rms_after_pct"] == residual["rms_after_pct"]
        assert row["residual_added_effects"] == residual["added_effects"]
        assert {e["name"]: e["share_pct"] for e in residual["effects"]} == {
            c: row[f"residual_{c}_pct"] for c in CANDIDATES if row[f"residual_{c}_pct"] is not None}


def test_one_run_equals_postproc_report_summary_json(batch, sweep, tmp_path):
    path = sweep[2]
    assert main(["report", str(path), "--out", str(tmp_path), "--quiet"]) == 0
    report = json.loads((tmp_path / "summary.json").read_text())
    row = batch[1][path.name]
    assert {s: row[f"{s}_pct"] for s in report["increase_pct"]} == report["increase_pct"]
    assert row["residual_added_effects"] == report["residual"]["added_effects"]
    assert row["lubricant_pct_1km"] == report["per_distance"][0]["lubricant_pct"]


def test_the_sweep_shows_the_penalty_falling_with_ambient(batch, sweep):
    """Numbers, not only rows: colder runs pay more, and the effects add up to the model total."""
    _, rows = batch
    ok = sorted((rows[path.name] for path in sweep), key=lambda r: r["ambient_degc"])
    assert [r["ambient_degc"] for r in ok] == pytest.approx(np.round(np.linspace(-7, 35, len(sweep)), 1))
    coldest, warmest = ok[0], ok[-1]
    assert coldest["measured_pct"] > warmest["measured_pct"] + 10
    assert coldest["lubricant_pct"] > warmest["lubricant_pct"]
    for row in ok:
        parts = sum(row[f"{e}_pct"] for e in ("lubricant", "catalyst_ignition", "catalyst_evvt", "engine_hardware"))
        assert parts == pytest.approx(row["model_total_pct"], abs=1e-3)
        assert row["total_pct_1km"] > row["total_pct_5km"] > row["model_total_pct"] * 0.9
        assert row["vehicle"] == "coldphase simulated vehicle" and row["cycle"] == "FTP-75"
        assert row["coolant_start_degc"] == pytest.approx(row["ambient_degc"], abs=3)
        assert not row["dq_not_cold_start"]


def test_worker_memory_is_bounded_by_one_run(batch):
    _, rows = batch
    by_worker: dict[int, list[float]] = {}
    for row in (r for r in rows.values() if r["status"] == "ok"):  # a failed run may peak lower than one analysed
        by_worker.setdefault(row["worker_pid"], []).append(row["worker_peak_rss_mb"])
    assert len(by_worker) == 2, "both workers took runs"
    for peaks in by_worker.values():
        assert max(peaks) < PEAK_RSS_LIMIT_MB
        assert max(peaks) / min(peaks) < PEAK_GROWTH_LIMIT
    assert all(math.isfinite(row["duration_s"]) and row["duration_s"] > 0 for row in rows.values())
