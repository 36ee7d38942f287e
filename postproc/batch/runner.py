"""A batch: the runs not done yet, one task each, a part written as each task finishes.

Dask retries a task whose worker died (up to ``distributed.scheduler.allowed-failures``
times, then ``KilledWorker``); the part's name is the run's, so a retried run still
gives one row. Rows are written by this process, not by the workers, so a remote
cluster needs to read the runs but never to reach DIR.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from uuid import uuid4

import pyarrow as pa
from distributed import Client, as_completed
from distributed.client import FutureCancelledError
from distributed.scheduler import KilledWorker

from coldphase.errors import DeviceError
from postproc.batch.runs import RunRef
from postproc.batch.store import ResultStore
from postproc.batch.task import BatchOptions, analyse_run

Progress = Callable[[int, int, dict[str, Any]], None]  # (finished, to do, the row just written)


@dataclass
class BatchResult:
    table: pa.Table  # one row per run of the batch
    path: Path  # DIR/fleet.parquet
    analysed: int  # by this invocation
    resumed: int  # finished by an earlier one and skipped


def _killed_row(run: RunRef, error: KilledWorker) -> dict[str, Any]:
    return run.identity() | {"status": "error", "error_kind": "KilledWorker",
                             "error": "its worker process died every time it ran this run "
                                      f"(out of memory? a crash in a file reader?): {error}"}


def run_batch(client: Client, runs: list[RunRef], store: ResultStore, options: BatchOptions,
              progress: Progress | None = None) -> BatchResult:
    """Analyse the runs without a finished part on ``client``'s cluster; the table of them all."""
    todo = [run for run in runs if not store.done(run)]
    batch = uuid4().hex[:8]  # task keys unique to this batch, on a cluster others may share
    futures = {client.submit(analyse_run, run, options, key=f"analyse-{run.path.stem}-{run.key}-{batch}"): run
               for run in todo}
    finished = 0
    try:
        for future in as_completed(futures):
            run = futures.pop(future)
            try:
                row = future.result()
            except KilledWorker as error:
                row = _killed_row(run, error)
            store.write(run, row)
            future.release()
            finished += 1
            if progress is not None:
                progress(finished, len(todo), row)
    except FutureCancelledError:
        raise DeviceError(f"the Dask scheduler went away after {finished} of {len(todo)} runs; "
                          "run the batch again to resume") from None
    finally:
        client.cancel(list(futures))
    table, path = store.consolidate(runs)
    return BatchResult(table, path, finished, len(runs) - len(todo))
