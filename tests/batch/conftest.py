"""An ambient sweep of simulated FTP-75 runs (.mf4), a 2-worker LocalCluster, and the reports
of each run alone: made once per session and shared by the batch tests.

The sweep is small (``SWEEP_RUNS``): 50 runs take ~5 min to simulate and ~2.5 min to batch
on 2 shared cores, so benchmarks/bench_batch.py runs the full 50 and checks them the same way.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from tests.helpers import batch as batch_helpers
import cloudpickle
import pytest
from distributed import Client

from postproc.batch.cluster import open_client

SWEEP_RUNS = 6

cloudpickle.register_pickle_by_value(batch_helpers)


@pytest.fixture(scope="session")
def client() -> Iterator[Client]:
    with open_client(workers=2) as client:
        yield client


@pytest.fixture(scope="session")
def sweep(tmp_path_factory: pytest.TempPathFactory, client: Client) -> list[Path]:
    root = tmp_path_factory.mktemp("batch_runs")
    specs = batch_helpers.sweep_specs(root, SWEEP_RUNS)
    return [Path(p).resolve() for p in client.gather(client.map(batch_helpers.simulate_to, *zip(*specs), pure=False))]


@pytest.fixture(scope="session")
def reports(sweep: list[Path], client: Client) -> dict[Path, dict[str, Any]]:
    """summary.json's dict of each run, analysed alone (``analyse()`` + ``summary()``, one task a run)."""
    return dict(zip(sweep, client.gather(client.map(batch_helpers.report_summary, sweep, pure=False))))
