"""Simulated runs for the post-processor's tests, written once per session as real run files.

Each FTP-75 takes ~2 s to simulate and write; analyses are cached so the truth checks,
the report and the CLI tests share them.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from coldphase import testsheet
from coldphase.codec import DEFAULT_DBC
from coldphase.runfile import open_writer
from coldphase.records import FrameBatch, SignalBatch
from daq.sim.output import write_run
from daq.sim.simulator import SimConfig, simulate

AMBIENTS = {10.0: ".mf4", 25.0: ".mcap", 35.0: ".mcap"}  # one of them through the MDF 4 writer and reader


@pytest.fixture(scope="session")
def runs_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("pp_runs")


@pytest.fixture(scope="session")
def ftp_runs(runs_dir: Path) -> dict[float, Path]:
    """FTP-75 runs with only the paper's effects, at 10, 25 and 35 degC."""
    paths = {}
    for ambient, suffix in AMBIENTS.items():
        path = runs_dir / f"ftp_{ambient:g}c{suffix}"
        write_run(simulate(SimConfig(ambient_degc=ambient, seed=1)), path)
        paths[ambient] = path
    return paths




@pytest.fixture(scope="session")
def write_recording() -> Callable[..., Path]:
    return _write_recording


def _write_recording(path: Path, frames: FrameBatch, signals: dict[str, SignalBatch], test_toml: str | None,
                     recorder: dict | None = None, sidecar: bool = True,
                     events: tuple[tuple[int, str, str], ...] = ()) -> Path:
    """A run file as a recorder writes it (batches of 10,000 frames), with its sidecar."""
    with open_writer(path, dbc=DEFAULT_DBC, test_toml=test_toml, recorder=recorder or {"recorder": "tests"}) as writer:
        for start in range(0, len(frames), 10_000):
            writer.write_frames(frames.take(slice(start, start + 10_000)))
        for batch in signals.values():
            writer.write_signals(batch)
        for event in events:
            writer.write_event(*event)
    if sidecar and test_toml is not None:
        testsheet.sidecar_path(path).write_text(test_toml)
    return path


@pytest.fixture(scope="session")
def dyno_plain(runs_dir: Path) -> Path:
    """Exactly what the brief validates on: `daq simulate --cycle dyno --viscosity-exponent 0.22`; the simulated
    lab puts spare thermocouple channel 2 on the cylinder head for the dyno test."""
    path = runs_dir / "dyno_022.mcap"
    subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "dyno", "--viscosity-exponent", "0.22",
                    "--out", str(path), "--quiet"], check=True, capture_output=True, timeout=120)
    return path
