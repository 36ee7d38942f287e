"""Simulated runs for the beyond-the-paper tests, written once per session (analysis_of, truth_of: tests/conftest.py)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from daq.sim.output import write_run
from daq.sim.simulator import SimConfig, simulate


@pytest.fixture(scope="session")
def sim_run(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """``sim_run(effects=(...), physics=(...), seed=1, ambient_degc=25.0)`` -> run file, cached."""
    root = tmp_path_factory.mktemp("beyond_runs")
    cache: dict[tuple, Path] = {}

    def get(**kw) -> Path:
        key = tuple(sorted(kw.items()))
        if key not in cache:
            name = "_".join(f"{k}-{'+'.join(v) if isinstance(v, tuple) else v}" for k, v in key) or "default"
            path = root / f"{name}.mcap"
            write_run(simulate(SimConfig(**kw)), path)
            cache[key] = path
        return cache[key]

    return get
