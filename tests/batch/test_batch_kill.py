"""A worker process SIGKILLed in the middle of a run: Dask retries the run, which ends up once in the table,
with the same numbers as the run alone."""

from __future__ import annotations

import os
from pathlib import Path

from tests.helpers import batch as batch_helpers
import pytest

from postproc.batch.runner import run_batch
from postproc.batch.runs import find_runs
from postproc.batch.store import RESULTS, ResultStore
from postproc.batch.task import BatchOptions

def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
def test_killed_worker_run_is_retried_and_counted_once(sweep, reports, client, tmp_path: Path):
    runs = find_runs([str(p) for p in sweep[:4]])
    victim = runs[1].path
    marker, log = tmp_path / "killed.pid", tmp_path / "starts.log"
    out = tmp_path / "out"
    plugin = batch_helpers.KillOnce(victim.stem, str(marker), str(log))
    client.register_plugin(plugin)
    try:
        result = run_batch(client, runs, ResultStore(out, BatchOptions()), BatchOptions())
    finally:
        client.unregister_worker_plugin(plugin.name)

    killed_pid = int(marker.read_text())
    assert not _alive(killed_pid)
    starts = [line.split() for line in log.read_text().splitlines()]
    victim_starts = [int(pid) for key, pid in starts if f"-{victim.stem}-" in key]
    assert len(victim_starts) == 2 and victim_starts[0] == killed_pid != victim_starts[1]

    rows = result.table.to_pylist()
    assert sorted(row["run"] for row in rows) == sorted(str(r.path) for r in runs)  # each run exactly once
    assert result.analysed == len(runs) and len(list((out / RESULTS).glob("*.parquet"))) == len(runs)
    assert all(row["status"] == "ok" for row in rows)
    row = next(row for row in rows if row["run"] == str(victim))
    assert row["worker_pid"] == victim_starts[1]
    assert {s: row[f"{s}_pct"] for s in reports[victim]["increase_pct"]} == reports[victim]["increase_pct"]
