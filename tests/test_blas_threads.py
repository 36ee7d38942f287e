"""The ``daq`` and ``postproc`` processes load OpenBLAS with one thread (coldphase/cli.one_blas_thread): its
pool spins on the other core after the import and after each call, which the recorder's writer and the
report's figure drawers need. A user's own OPENBLAS_NUM_THREADS is kept."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.helpers.paths import REPO

THREADS = ("import os, sys; from coldphase.cli import one_blas_thread; one_blas_thread(); import numpy, scipy.linalg; "
           "print(len(os.listdir('/proc/self/task')), os.environ['OPENBLAS_NUM_THREADS'])")


def threads_after_import(env_value: str | None) -> tuple[int, str]:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if env_value is not None:
        env["OPENBLAS_NUM_THREADS"] = env_value
    out = subprocess.run([sys.executable, "-c", THREADS], cwd=REPO, env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    return int(out[0]), out[1]


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads in /proc")
def test_numpy_and_scipy_start_no_blas_pool() -> None:
    assert threads_after_import(None) == (1, "1")  # numpy's and scipy's OpenBLAS: the main thread alone


@pytest.mark.skipif(not os.path.isdir("/proc/self/task") or (os.cpu_count() or 1) < 2, reason="needs 2 cores")
def test_a_users_own_setting_is_kept() -> None:
    threads, said = threads_after_import("2")
    assert said == "2" and threads > 1
