"""A run's frames as a lab's CAN log (written with python-can's own writers) and its ECU rasters as a
second file with a clock of its own: the inputs of ``postproc report LOG --ecu FILE``."""

from __future__ import annotations

from pathlib import Path

import can
import numpy as np

from coldphase import testsheet
from coldphase.records import (FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FrameBatch,
                               SignalBatch)
from coldphase.runfile import open_writer
from coldphase.runfile.base import RunData

WRITERS = {".blf": can.BLFWriter, ".asc": can.ASCWriter, ".trc": can.TRCWriter, ".log": can.CanutilsLogWriter}


def messages(frames: FrameBatch) -> list[can.Message]:
    lengths = frames.lengths()
    return [can.Message(timestamp=int(frames.timestamp_ns[k]) / 1e9, arbitration_id=int(frames.arbitration_id[k]),
                        is_extended_id=bool(f & FLAG_EXTENDED), is_remote_frame=bool(f & FLAG_REMOTE),
                        is_error_frame=bool(f & FLAG_ERROR), is_fd=bool(f & FLAG_FD), bitrate_switch=bool(f & FLAG_BRS),
                        error_state_indicator=bool(f & FLAG_ESI), dlc=int(lengths[k]),
                        data=bytes(frames.data[k, :lengths[k]]), channel=0)
            for k, f in enumerate(frames.flags.tolist())]


def write_log(frames: FrameBatch | list[can.Message], path: Path, test_toml: str | None = None) -> Path:
    """The frames through python-can's writer for ``path``'s suffix, and the bags beside it."""
    writer = WRITERS[path.suffix](path)
    try:
        for message in frames if isinstance(frames, list) else messages(frames):
            writer.on_message_received(message)
    finally:
        writer.stop()
    if test_toml is not None:
        testsheet.sidecar_path(path).write_text(test_toml)
    return path


def decimated(run: RunData, period_s: float = 0.1) -> RunData:
    """Every message at most once per ``period_s`` (the first frame of each id in each period): a lighter
    log of the same run, so four formats fit the test budget."""
    f = run.frames
    slot = (f.timestamp_ns - f.timestamp_ns[0]) // int(period_s * 1e9)
    key = slot * (1 << 32) + f.arbitration_id.astype(np.int64)
    _, first = np.unique(key, return_index=True)
    run.frames = f.take(np.sort(first))
    return run


def engine_speed_raster(run: RunData, log_frames: FrameBatch) -> SignalBatch:
    """The ECU rasters of ``run`` with the engine speed beside them, as INCA records the ECU's own
    (``nmot_w``): here the bus value held at each 10 ms sample."""
    from coldphase.codec import load_dbc
    from postproc.pipeline.decode import decode

    series = decode(log_frames, {}, load_dbc(), 0).series["EMS_EngSpeed"]
    batch = run.signals["10ms"]
    speed = np.interp(batch.timestamp_ns / 1e9, series.time_s, series.values)
    return SignalBatch(batch.raster, batch.names + ["EMS_EngSpeed"], batch.timestamp_ns,
                       np.column_stack([batch.values, speed]), list(batch.units) + ["rpm"])


def write_ecu_file(run: RunData, path: Path, offset_s: float = 0.0, drift_ppm: float = 0.0,
                   cut_s: tuple[float, float] = (0.0, 0.0)) -> Path:
    """The run's ECU rasters (with engine speed) as a separate file on a clock ``offset_s`` ahead of the
    log's at the log's start and ``drift_ppm`` fast, started ``cut_s[0]`` late and stopped ``cut_s[1]`` early."""
    origin = int(run.frames.timestamp_ns[0])
    end = int(run.frames.timestamp_ns[-1])
    rasters = dict(run.signals)
    rasters["10ms"] = engine_speed_raster(run, run.frames)
    with open_writer(path, recorder={"name": "INCA-like ECU file (tests)"}) as writer:
        for batch in rasters.values():
            keep = (batch.timestamp_ns >= origin + cut_s[0] * 1e9) & (batch.timestamp_ns <= end - cut_s[1] * 1e9)
            since = (batch.timestamp_ns[keep] - origin).astype(np.float64)
            stamps = origin + np.rint(offset_s * 1e9 + since * (1 + drift_ppm * 1e-6)).astype(np.int64)
            writer.write_signals(SignalBatch(batch.raster, batch.names, stamps, batch.values[keep], batch.units))
    return path


def write_mcap(run: RunData, path: Path) -> Path:
    """The run (its frames and rasters, its DBC and bags) as a run file of ours: the reference."""
    dbc = run.attachments.get("vehicle.dbc", b"").decode() or None
    with open_writer(path, dbc=dbc, test_toml=run.metadata.get("test_toml"),
                     recorder=run.metadata.get("recorder")) as writer:
        for start in range(0, len(run.frames), 10_000):
            writer.write_frames(run.frames.take(slice(start, start + 10_000)))
        for batch in run.signals.values():
            writer.write_signals(batch)
    return path
