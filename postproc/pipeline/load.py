"""Load a run for analysis: the file, its test metadata, its DBC, on vehicle time.

Whoever wrote the file (``daq record``, the simulator, INCA, CANape), this hands on
the same thing: frames, ECU samples by contract name, the bags and the DBC. A
recording made from a source that ran N x faster than real time (``time_scale`` in
the recorder metadata) is stretched back here, so every later step sees vehicle
seconds and the phases line up with the 1 Hz schedule.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from coldphase import dbcs
from coldphase.cycles import FTP75, Cycle, shipped
from coldphase.dbcs import DbcOption
from coldphase.errors import DataError
from coldphase.runfile import read_run
from coldphase.runfile.meta import time_scale
from coldphase.records import FrameBatch, SignalBatch
from postproc.pipeline.types import Bags, LoadedRun, origin_ns


def _stretch(stamps: np.ndarray, origin_ns: int, scale: float) -> np.ndarray:
    """t0 + (t - t0) * N: source time -> vehicle time."""
    return origin_ns + np.rint((stamps - origin_ns).astype(np.float64) * scale).astype(np.int64)


def load_run(path: str | Path, dbc_options: tuple[DbcOption, ...] = (),
             progress: Callable[[str, float], None] | None = None) -> LoadedRun:
    """Read ``path`` (and its ``NAME.test.toml``), rescaled to vehicle time and in time order; its frames
    decoded with ``dbc_options`` (the user's --dbc) where given, else with the run's own DBC."""
    path = Path(path)
    run = read_run(path, progress)
    notes = list(run.notes)
    scale = time_scale(run.metadata.get("recorder", {}), path)
    dbc = dbcs.for_run(run.attachments, notes, len(run.frames), options=dbc_options)
    frames, signals, events = run.frames, dict(run.signals), list(run.events)
    if scale != 1.0:
        origin = origin_ns(path, frames, signals)
        frames = FrameBatch(_stretch(frames.timestamp_ns, origin, scale), frames.channel,
                            frames.arbitration_id, frames.flags, frames.dlc, frames.data)
        signals = {k: SignalBatch(b.raster, b.names, _stretch(b.timestamp_ns, origin, scale), b.values,
                                  b.units, b.exact, b.texts) for k, b in run.signals.items()}
        events = [{**e, "time_ns": int(_stretch(np.array([int(e["time_ns"])]), origin, scale)[0])}
                  for e in run.events if "time_ns" in e]
        notes.append(f"recorded from a source running {scale:g} x real time: timestamps stretched to vehicle time")
    if not run.complete:
        notes.append("the run file was not closed cleanly: analysed what could be recovered")
    frames, signals = _in_time_order(path, frames, signals, notes)
    return LoadedRun(path, frames, signals, dbc, run.metadata.get("test") or {}, scale, events, run.quality,
                     tuple(notes), complete=run.complete, recorder=dict(run.metadata.get("recorder") or {}))


BACKWARD_LIMIT_S = 1.0  # a clock set back further than this overlaps data; less is receive jitter


def _in_time_order(path: Path, frames: FrameBatch, signals: dict[str, SignalBatch],
                   notes: list[str]) -> tuple[FrameBatch, dict[str, SignalBatch]]:
    """Everything after this searches time with ``searchsorted``: timestamps that go backwards
    would give wrong numbers without any error. A step back of more than a second (a clock set
    back) is a ``DataError``; a little disorder (jitter between buses) is sorted and noted (in ``notes``)."""
    origin = origin_ns(path, frames, signals)
    series = [("CAN frames", frames.timestamp_ns)]
    series += [(f"ECU raster {name}", batch.timestamp_ns) for name, batch in signals.items()]
    for label, stamps in series:
        if len(stamps) < 2:
            continue
        steps = np.diff(stamps)
        back = int(np.argmin(steps))
        if steps[back] >= 0:
            continue
        if -steps[back] > BACKWARD_LIMIT_S * 1e9:
            raise DataError(f"{path}: {label} timestamps go back by {-steps[back] / 1e9:.1f} s at "
                            f"{(stamps[back] - origin) / 1e9:.1f} s into the run (a clock set back?): "
                            "the phases cannot be timed")
        notes.append(f"{label}: {int(np.sum(steps < 0))} timestamps out of order (up to "
                     f"{-steps[back] / 1e6:.1f} ms), sorted")
    if len(frames) > 1 and np.any(np.diff(frames.timestamp_ns) < 0):
        frames = frames.take(np.argsort(frames.timestamp_ns, kind="stable"))
    ordered = {name: b.rows(np.argsort(b.timestamp_ns, kind="stable"))
               if len(b) > 1 and np.any(np.diff(b.timestamp_ns) < 0) else b for name, b in signals.items()}
    return frames, ordered


MAX_BAG_G = 100_000.0  # 100 kg of fuel in one phase: no vehicle's; an infinite bag once overflowed the report


def _positive(bags: dict[str, Any], key: str, where: str) -> float:
    value = bags.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= MAX_BAG_G:
        raise DataError(f"{where}: [bags] {key} must be a positive number of grams (at most {MAX_BAG_G:g}), "
                        f"got {value!r}")
    return float(value)


def _fuel_property(fuel: dict[str, Any], key: str, where: str, low: float, high: float) -> float | None:
    """[fuel]'s LHV or density where the sheet gives one, in the engine file's own limits: a text or a zero
    was once dropped unsaid (then the engine file's fuel was used)."""
    if key not in fuel:
        return None
    value = fuel[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
        raise DataError(f"{where}: [fuel] {key} must be a number in {low:g}..{high:g}, got {value!r}")
    return float(value)


def bags_of(test: dict[str, Any], where: str, hot_test: dict[str, Any] | None = None,
            cycle: Cycle | None = None) -> Bags:
    """Each analysed phase's cold bag (``<phase>_fuel_g``) and hot one (``<hot repeat>_fuel_g``; FTP-75:
    phase1 and phase3); with two files, a hot bag may come from the hot file's metadata."""
    cycle = cycle or shipped(FTP75)
    bags = dict(test.get("bags") or {})
    hot_keys = [f"{p.repeat_name}_fuel_g" for p in cycle.analysed]
    for key in hot_keys:
        if hot_test is not None and key not in bags:
            bags[key] = (hot_test.get("bags") or {}).get(key)
    if not bags:
        raise DataError(f"{where}: no [bags] in the test metadata (NAME.test.toml or embedded)")
    fuel = test.get("fuel")
    fuel = fuel if isinstance(fuel, dict) else {}
    lhv = _fuel_property(fuel, "lhv_mj_per_kg", where, 10, 60)
    density = _fuel_property(fuel, "density_kg_per_l", where, 0.5, 1.2)
    cold = {p.name: _positive(bags, f"{p.name}_fuel_g", where) for p in cycle.analysed}
    hot = {p.name: _positive(bags, key, where) for p, key in zip(cycle.analysed, hot_keys)}
    cold_g, hot_g = sum(cold.values()), sum(hot.values())
    if hot_g > 2 * cold_g:  # the same trace, warm: it cannot burn twice the cold phase's fuel
        what = (f"[bags] {hot_keys[0]} = {hot_g:g} g is more than twice {cycle.analysed[0].name}_fuel_g = {cold_g:g} g"
                if len(cold) == 1 else f"the hot repeat's bags ({hot_g:g} g) are more than twice the cold test's "
                f"({cold_g:g} g)")
        raise DataError(f"{where}: {what}: impossible for the hot phase (swapped or mistyped bags?)")
    return Bags(cold_g, hot_g, lhv * 1e6 if lhv is not None else None, density, cold, hot)
