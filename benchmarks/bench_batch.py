"""``postproc batch`` throughput: runs per minute for the serial loop, 1 and 2 Dask workers.

Simulates N FTP-75 runs (.mf4) over an ambient sweep (-7 to 35 degC) with the simulator's
optional effects mixed in (the tests' sweep, tests/helpers/batch.py), then analyses
all of them three ways: the plain serial loop in this process (``analyse_run`` run by run),
and ``run_batch`` on a LocalCluster of 1 and of 2 worker processes. Rates are wall clock on
the batch alone (the cluster already up; its start-up is printed apart). The machine is
shared, so the load average and the CPU seconds per run (the worker process's, so its Dask
threads count) are printed with them. Every batch row must equal the serial loop's row,
number for number, and each worker's peak RSS must stop growing after its first runs
(bounded by one run, not by the batch).

    python benchmarks/bench_batch.py [--runs 50] [--dir DIR] [--workers 1,2]
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd

from postproc.batch.cluster import open_client
from postproc.batch.runner import run_batch
from postproc.batch.runs import find_runs
from postproc.batch.schema import SCHEMA
from postproc.batch.store import ResultStore
from postproc.batch.task import BatchOptions, analyse_run
from postproc.fleet.html import write_fleet_page

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script: the repo root, for tests.helpers
from tests.helpers import batch as batch_helpers  # noqa: E402  (the sweep the tests use; pickled by value for the workers)

cloudpickle.register_pickle_by_value(batch_helpers)

PER_RUN = ("run", "file_size", "file_mtime_ns", "worker", "worker_pid", "duration_s", "cpu_s", "worker_rss_mb",
           "worker_peak_rss_mb")
MEMORY_GROWTH_LIMIT = 1.05  # a worker's peak after its last run against half way through its runs


def write_sweep(root: Path, n: int) -> None:
    """The tests' sweep (tests/helpers/batch.py), N runs, simulated on a 2-worker LocalCluster."""
    specs = batch_helpers.sweep_specs(root, n)
    with open_client(workers=2) as client:
        client.gather(client.map(batch_helpers.simulate_to, *zip(*specs), pure=False))


def numbers(row: dict) -> dict:
    """The row without where, when and how it ran: what must not depend on the scheduler."""
    return {k: row.get(k) for k in SCHEMA.names if k not in PER_RUN}


def same(a: dict, b: dict) -> bool:
    def equal(x, y) -> bool:
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            return True
        return x == y
    return all(equal(a[k], b[k]) for k in a)


def memory(table: pd.DataFrame) -> tuple[float, float, float]:
    """Largest peak RSS of a worker after its first run and after its last, and the largest growth of a
    worker's peak over the second half of its runs: ~1 when memory is bounded by one run, not by the batch."""
    firsts, lasts, growth = [], [], []
    for _, runs in table.groupby("worker_pid"):
        peaks = np.sort(runs["worker_peak_rss_mb"].to_numpy())  # VmHWM only grows: sorted is run order
        firsts.append(peaks[0])
        lasts.append(peaks[-1])
        growth.append(peaks[-1] / peaks[len(peaks) // 2])
    return max(firsts), max(lasts), max(growth)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--dir", type=Path, help="keep the runs and outputs here (default: a temporary folder)")
    parser.add_argument("--workers", default="1,2", help="worker counts to time, comma separated")
    args = parser.parse_args()
    root = args.dir or Path(tempfile.mkdtemp(prefix="bench_batch_"))
    runs_dir = root / "runs"
    t = time.perf_counter()
    if not list(runs_dir.glob("**/*.mf4")):
        write_sweep(runs_dir, args.runs)
    runs = find_runs([str(runs_dir / "**" / "*.mf4")])
    print(f"{len(runs)} simulated FTP-75 runs (.mf4, {sum(r.size for r in runs) / 1e6:.0f} MB) in {runs_dir}, "
          f"{time.perf_counter() - t:.0f} s; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    options = BatchOptions()

    t = time.perf_counter()
    serial = {str(run.path): analyse_run(run, options) for run in runs}
    serial_s = time.perf_counter() - t
    ok = sum(row["status"] == "ok" for row in serial.values())
    cpu_s = np.mean([row["cpu_s"] for row in serial.values()])
    print(f"serial loop:  {len(runs) / serial_s * 60:5.1f} runs/min ({serial_s:.0f} s, {ok} ok), "
          f"CPU {cpu_s:.2f} s/run, load {os.getloadavg()[0]:.1f}")

    failures = 0
    for workers in (int(w) for w in args.workers.split(",")):
        out = root / f"out_{workers}w"
        shutil.rmtree(out, ignore_errors=True)  # a batch left there would be resumed, not timed
        t = time.perf_counter()
        with open_client(workers=workers) as client:
            startup_s = time.perf_counter() - t
            t = time.perf_counter()
            result = run_batch(client, runs, ResultStore(out, options), options)
            batch_s = time.perf_counter() - t
        table = result.table.to_pandas()
        rows = {row["run"]: row for row in result.table.to_pylist()}
        mismatched = [run for run, row in rows.items() if not same(numbers(row), numbers(serial[run]))]
        first_mb, last_mb, growth = memory(table)
        counted_once = len(rows) == len(runs) == result.table.num_rows and result.analysed == len(runs)
        failures += bool(mismatched) + (not counted_once) + (growth > MEMORY_GROWTH_LIMIT)
        print(f"{workers} worker{'s' if workers > 1 else ' '}:    {len(runs) / batch_s * 60:5.1f} runs/min "
              f"({batch_s:.0f} s, cluster start-up {startup_s:.1f} s, x{serial_s / batch_s:.2f} the serial loop), "
              f"worker CPU {table['cpu_s'].mean():.2f} s/run, load {os.getloadavg()[0]:.1f}; rows equal to the "
              f"serial loop's: {len(rows) - len(mismatched)} of {len(runs)}; worker peak RSS {first_mb:.0f} MB "
              f"after its first run, {last_mb:.0f} MB after its last, x{growth:.3f} over its second half "
              f"(limit {MEMORY_GROWTH_LIMIT})")
        write_fleet_page(table, out)
    print(f"fleet pages and tables in {root}/out_*w/")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
