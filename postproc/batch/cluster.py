"""Where the tasks run: a LocalCluster of worker processes, or an existing cluster by address.

One thread per worker: a worker holds one run at a time, so its memory is one run's,
and the GIL-bound parts of the pipeline do not share a process. Dask's own log lines are
silenced: what goes wrong with a run reaches its row (a lost worker is retried, and one
that keeps dying is ``KilledWorker``), and the command line stays one line per problem.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext

import dask
from distributed import Client, LocalCluster
from distributed.utils import silence_logging_cmgr

from coldphase.errors import DeviceError

CONNECT_TIMEOUT = "10s"
# Dask's defaults for worker processes, undone for a run's pipeline (benchmarks/bench_batch.py):
# MALLOC_TRIM_THRESHOLD_ makes glibc return memory at every free, which costs ~40 % more CPU per run
# (0.92 against 0.65 s); without it a worker's peak RSS still levels off after a few runs (~440 MB
# against ~380 MB), whatever the batch size. The statistical profiler costs ~5 % and nobody sees it
# without a dashboard.
WORKER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                 "distributed.worker.profile.enabled": False}


@contextmanager
def open_client(scheduler: str | None = None, workers: int = 2) -> Iterator[Client]:
    """A client on ``scheduler`` (``tcp://host:8786``), or on a new LocalCluster of ``workers``."""
    if scheduler is not None:
        with silence_logging_cmgr(logging.CRITICAL):  # what LocalCluster's silence_logs does
            try:
                client = Client(scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as error:
                raise DeviceError(f"cannot reach the Dask scheduler at {scheduler}: {error}") from None
            with client:
                yield client
        return
    with _children_ignore_sigint(), dask.config.set(WORKER_CONFIG):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.CRITICAL)
    with cluster, Client(cluster) as client:
        yield client


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _children_ignore_sigint():
    """Ctrl-C in a terminal reaches the whole process group: the nannies and workers would each die
    with a traceback. Spawned while SIGINT is ignored, they inherit that (and so do the workers a
    nanny restarts); this process alone handles Ctrl-C and closes the cluster."""
    return _sigint_ignored() if threading.current_thread() is threading.main_thread() else nullcontext()
