"""Write a simulated run straight to a run file, as if it had been recorded, with its sidecars.

The post-processor's tests and the offline demo use this: the same file layout as
``daq record`` writes, without pacing the run out on a bus.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from coldphase import testsheet
from coldphase.codec import DEFAULT_DBC
from coldphase.records import FrameBatch, SignalBatch
from coldphase.shipped import SIM_SOURCE, SIM_VEHICLE
from daq.sim.ecu.signals import broadcast_frames, ecu_samples, test_metadata
from daq.sim.run import SimulatedRun

BATCH_FRAMES = 10_000


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [round(float(x), 6) for x in value]
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def write_truth(run: SimulatedRun, path: Path) -> Path:
    target = testsheet.truth_path(path)
    target.write_text(json.dumps(_jsonable(run.truth), indent=1))
    return target


def write_run(run: SimulatedRun, path: str | Path, command: str = "daq simulate") -> list[Path]:
    """The run file, ``NAME.test.toml`` and ``NAME.truth.json``; returns the paths written."""
    from coldphase.runfile import open_writer

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta_text = testsheet.dumps(test_metadata(run))
    frames = broadcast_frames(run)
    signals = ecu_samples(run)
    recorder = {"recorder": SIM_VEHICLE, "command": command, "source": SIM_SOURCE}
    with open_writer(path, dbc=DEFAULT_DBC, test_toml=meta_text, recorder=recorder) as writer:
        _write_interleaved(writer, frames, signals)
    sidecar = testsheet.sidecar_path(path)
    sidecar.write_text(meta_text)
    return [path, sidecar, write_truth(run, path)]


def _write_interleaved(writer, frames: FrameBatch, signals: dict[str, SignalBatch]) -> None:
    """Frames and ECU samples in time order, a batch at a time, as a recorder would write them."""
    starts = list(range(0, len(frames), BATCH_FRAMES)) or [0]
    # Batch k owns the time window [start of batch k, start of batch k+1); the ends are open.
    bounds = [int(frames.timestamp_ns[s]) for s in starts[1:]]
    edges = [np.iinfo(np.int64).min, *bounds, np.iinfo(np.int64).max]
    for k, start in enumerate(starts):
        if len(frames):
            writer.write_frames(frames.take(slice(start, start + BATCH_FRAMES)))
        for batch in signals.values():
            rows = (batch.timestamp_ns >= edges[k]) & (batch.timestamp_ns < edges[k + 1])
            if rows.any():
                writer.write_signals(batch.rows(rows))
