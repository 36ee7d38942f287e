"""The records the pipeline hands on, in one place: each built once, frozen, and read downstream.

``load`` gives a ``LoadedRun``, ``prepare`` a ``Prepared`` (decoded, on the whole-run table), the phase
finder ``Phase``s gathered in ``Found``; ``measured`` the ECU's ``MeasuredFuel``; ``inputs`` the
``PhaseInputs`` the models read (``postproc.models`` imports them from here, so the pipeline needs
nothing of the models). The decoder's ``Series`` and frame checks are filled while it decodes; every
other record is frozen.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from coldphase.errors import DataError
from coldphase.records import FrameBatch, SignalBatch
from coldphase.shipped import SIM_SOURCE, SIM_VEHICLE
from postproc.schedule import Cycle

if TYPE_CHECKING:  # a figure drawer unpickles these types without cantools (postproc/figure_worker.py)
    from coldphase import dbcs

GAP_S = 2.0  # a silence longer than this (key-off, a recorder stop) is a gap, not lost frames (decode.py)
Progress = Callable[[str, float], None]  # (what is being done, overall fraction done 0..1)


def silent(_: str, __: float) -> None:
    return None


@dataclass(frozen=True)
class Share:
    """A step's part of the overall progress: ``report(what, f)`` says ``start + f * width``."""

    progress: Progress
    start: float
    width: float

    def report(self, what: str, fraction: float) -> None:
        self.progress(what, self.start + fraction * self.width)


@dataclass
class Series:
    """One signal on the run's time axis (seconds from the run's origin)."""

    time_s: np.ndarray
    values: np.ndarray
    unit: str
    source: str  # "CAN EMS_1", "ECU 10ms", ...
    kind: str  # "continuous", "boolean" (0/1) or "state" (a few integer levels)


@dataclass
class MessageQuality:
    """What the checks found on one message id."""

    name: str
    frame_id: int
    frames: int = 0
    valid: int = 0
    length: int = 8  # the DBC's payload bytes
    bad_dlc: int = 0
    bad_lengths: dict[int, int] = field(default_factory=dict)  # payload bytes -> frames failing the DLC check
    bad_checksum: int = 0
    bad_counter: int = 0  # alive counter did not move: a repeated (stale) frame
    lost: int = 0  # frames missing, from counter jumps (or the period, without a counter)
    gaps: list[tuple[float, float]] = field(default_factory=list)  # (start_s, duration_s): decode.GAP_S silences
    out_of_range: dict[str, int] = field(default_factory=dict)  # signal -> samples outside the DBC range

    @property
    def invalid(self) -> int:
        return self.bad_dlc + self.bad_checksum + self.bad_counter

    def why_invalid(self) -> str:
        """Why frames gave no sample, e.g. "579 with 6 bytes (the DBC says 8)", "12 bad checksums"."""
        parts = [f"{n} with {size} bytes" for size, n in sorted(self.bad_lengths.items())]
        if parts:
            parts[-1] += f" (the DBC says {self.length})"
        parts += [f"{self.bad_checksum} with a bad checksum"] if self.bad_checksum else []
        parts += [f"{self.bad_counter} with a repeated alive counter"] if self.bad_counter else []
        parts += [f"{name}: {n} outside the DBC's range" for name, n in self.out_of_range.items()]
        return ", ".join(parts)


@dataclass
class FrameQuality:
    """The frame checks of one run, message by message."""

    messages: list[MessageQuality]
    unknown_ids: dict[int, int]  # id -> frames of ids the DBC does not know
    error_frames: int
    remote_frames: int

    @property
    def invalid(self) -> int:
        return sum(m.invalid for m in self.messages)

    @property
    def lost(self) -> int:
        return sum(m.lost for m in self.messages)


@dataclass(frozen=True)
class Decoded:
    """A run's signals by name, what the frame checks found, and what decoding noted."""

    series: dict[str, Series]
    quality: FrameQuality
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class ClockFit:
    """How the second file's clock relates to the log's, and how well that is known."""

    signal: str
    offset_s: float  # the ECU clock's reading minus the log's at the log's first sample
    drift_ppm: float  # how much faster the ECU clock runs, parts per million
    correlation: float  # Pearson correlation of the two signals once aligned
    lag_rms_ms: float  # scatter of the windows' lags about the fitted line
    windows: int  # windows the drift was fitted on

    def to_log_time(self, ecu_s: np.ndarray) -> np.ndarray:
        return (np.asarray(ecu_s, dtype=np.float64) - self.offset_s) / (1.0 + self.drift_ppm * 1e-6)

    def as_dict(self) -> dict[str, float | int | str]:
        return {"signal": self.signal, "offset_s": round(self.offset_s, 6), "drift_ppm": round(self.drift_ppm, 3),
                "correlation": round(self.correlation, 5), "lag_rms_ms": round(self.lag_rms_ms, 3),
                "windows": self.windows}

    def sentence(self) -> str:
        return (f"the clocks were aligned on {self.signal}: the ECU file's clock is {self.offset_s:+.3f} s off and "
                f"runs {self.drift_ppm:+.1f} ppm fast (correlation {self.correlation:.3f}, lag scatter "
                f"{self.lag_rms_ms:.1f} ms rms over {self.windows} windows)")


@dataclass(frozen=True)
class Merged:
    """A log's decoded signals with the ECU file's, and how the two clocks were aligned."""

    decoded: Decoded
    clock: ClockFit


@dataclass(frozen=True)
class LoadedRun:
    """One run file on vehicle time, with what the analysis needs from its metadata."""

    path: Path
    frames: FrameBatch
    signals: dict[str, SignalBatch]  # raster -> samples of physical channels
    dbc: dbcs.Databases  # the run's own DBC, or the user's --dbc (coldphase/dbcs.py)
    test: dict[str, Any]  # parsed test metadata ([test], [fuel], [bags])
    time_scale: float
    events: list[dict[str, Any]]
    recorder_quality: dict[str, Any]
    notes: tuple[str, ...] = ()
    complete: bool = True  # False: the file was not closed or is damaged; the reader's notes say what was lost
    recorder: dict[str, Any] = field(default_factory=dict)  # who wrote the file (recorder metadata)

    @property
    def from_simulator(self) -> bool:
        """Written by ``daq simulate``, or recorded from it (its test sheet names the simulated car)."""
        vehicle = (self.test.get("test") or {}).get("vehicle")
        return self.recorder.get("source") == SIM_SOURCE or vehicle == SIM_VEHICLE

    @property
    def origin_ns(self) -> int:
        """The earliest timestamp of the run: time zero of its analysis."""
        return origin_ns(self.path, self.frames, self.signals)


def origin_ns(path: Path, frames: FrameBatch, signals: dict[str, SignalBatch]) -> int:
    """The earliest timestamp of a run's frames and samples."""
    starts = [int(frames.timestamp_ns[0])] if len(frames) else []
    starts += [int(b.timestamp_ns[0]) for b in signals.values() if len(b)]
    if not starts:
        raise DataError(f"{path}: the run holds no CAN frames and no ECU samples")
    return min(starts)


@dataclass(frozen=True)
class Bags:
    """The emissions lab's fuel per phase (carbon balance), and the fuel's properties: the cold test's and
    its hot repeat's totals over the cycle's analysed phases, and each phase's bag by its name."""

    cold_g: float
    hot_g: float
    lhv_j_per_kg: float | None
    density_kg_per_l: float | None
    cold_phases_g: dict[str, float] = field(default_factory=dict)
    hot_phases_g: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Prepared:
    """One file loaded, decoded and on the whole-run table (``prepare.window`` cuts a phase from it)."""

    loaded: LoadedRun
    decoded: Decoded
    table: pd.DataFrame  # the whole run (all or some signals), a row per DT_S from the run's origin
    clock: ClockFit | None = None  # with the ECU's variables from a second file: how its clock was aligned

    @property
    def path(self) -> Path:
        return self.loaded.path


@dataclass(frozen=True)
class Phase:
    """One driven phase: rows [start_row, start_row + rows) of its file's aligned table."""

    role: str  # "cold" or "hot" (the cold test's analysed phases and their hot repeat)
    source: Path
    start_s: float  # in the file's seconds: the engine start when there is one, else the schedule match
    rows: int
    dt_s: float
    distance_km: float
    correlation: float  # normalised cross-correlation of speed with the schedule
    rms_error_kmh: float
    outside_tolerance_s: float  # time outside the FTP's 2 mph / 1 s band
    key_on_s: float | None  # engine start, in the file's seconds (None: running from the recording's start)
    engine_off_before_s: float | None  # how long the engine was off before that start (the soak)

    @property
    def end_s(self) -> float:
        return self.start_s + self.rows * self.dt_s

    @property
    def start_row(self) -> int:
        """The first row of the phase in its file's whole-run table."""
        return int(round(self.start_s / self.dt_s))


@dataclass(frozen=True)
class Found:
    """The prepared files (one object twice for a single run) and the phases found in them."""

    cold_file: Prepared
    hot_file: Prepared
    cold_phase: Phase
    hot_phase: Phase
    cycle: Cycle

    @property
    def files(self) -> list[Prepared]:
        return [self.cold_file] if self.hot_file is self.cold_file else [self.cold_file, self.hot_file]


@dataclass(frozen=True)
class MeasuredFuel:
    """One phase's ECU fuel flow in g/s per row (None when the run has no ECU fuel signal)."""

    source: str  # the signal it came from
    ecu_g_s: np.ndarray
    ecu_total_g: float


@dataclass(frozen=True, kw_only=True)
class PhaseInputs:
    """What the model reads of one phase, row by row at the same time in phase."""

    speed_rpm: np.ndarray
    torque_nm: np.ndarray
    fuelled_fraction: np.ndarray  # engine running and fuel not cut, 0..1
    oil_degc: np.ndarray
    coolant_degc: np.ndarray
    spark_retard_deg: np.ndarray
    evo_deg: np.ndarray
    head_degc: np.ndarray | None = None  # a cylinder-head thermocouple, where one reads the whole phase
    wall_estimate_degc: np.ndarray | None = None  # models/wall_estimate.py, where the engine file has the node
    gear: np.ndarray | None = None  # TCU_GearActual, where the TCU is on the bus
    converter_locked: np.ndarray | None = None  # TCU_TccState locked


@dataclass(frozen=True)
class Stabilised:
    """Phase 2's warm rows, ready to join the hot phase's in the map fit."""

    inputs: PhaseInputs  # fuelled_fraction is 0 on the rows not yet warm
    fuel_g_s: np.ndarray  # the ECU's fuel flow, as the hot phase's (unscaled: the bag scales the map)
    warm_rows: int
