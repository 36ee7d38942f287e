"""What a simulated test is (``SimConfig``) and what it leaves (``SimulatedRun``), shared by every
test procedure, the truth and the ECU side, so none of them imports the simulator that runs them.

The physics runs at 10 Hz (every time constant of the car is far longer); each step appends
one row of named columns. Besides what a real car shows, every step keeps the fuel it would
have burned with each effect switched off in turn (``TRUTH_STAGES``), the known answer the
post-processor is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from daq.sim.params import VehicleModel

DT_S = 0.1
DYNO_CYCLE = "dyno"  # daq.sim.procedures.dyno: the engine warming up at one operating point
MOTORING_CYCLE = "motoring"  # daq.sim.procedures.motoring: fuel cut, conditioned oil and coolant, speed steps

# Per-step fuel with effects added in this order (the paper's, then the optional effects); the last
# one is what the car burns.
TRUTH_STAGES = ("hot_map", "lubricant", "catalyst_ignition", "catalyst_evvt", "engine_hardware",
                "alternator_recharge", "gearbox_oil_drag", "exhaust_heater", "post_injection", "cold_enrichment")


@dataclass(frozen=True)
class SimConfig:
    cycle: str = "ftp75"  # a shipped cycle (coldphase.cycles) or a procedure; with cycle_file, the user's cycle's name
    cycle_file: str | None = None  # a user's cycle CSV (coldphase.cycles.from_csv)
    hot_repeat: bool = False  # after the cold test, a soak and its analysed phases again from a hot start
    ambient_degc: float = 25.0
    soak_s: float = 600.0  # engine off before the hot repeat (FTP-75: before phase 3)
    seed: int = 1
    effects: tuple[str, ...] = ()
    viscosity_exponent: float = 0.25
    physics: tuple[str, ...] = ()  # richer physics than the paper's, daq.sim.vehicle.engine.PHYSICS
    head_thermocouple: bool = False  # the lab keeps its dyno head thermocouple (TC_Ch2) on for drives too
    bag_noise_pct: float = 0.3
    # The ECU's calibration where it differs from the car's own: (EngineParams field, value) pairs,
    # daq.sim.ecu.calibration.engine_overrides() of what the working page holds at the start.
    calibration: tuple[tuple[str, float], ...] = ()
    start_epoch_s: float = 1_767_225_600.0  # 2026-01-01T00:00:00Z: runs are reproducible to the byte
    model: VehicleModel = field(default_factory=VehicleModel)


@dataclass
class SimulatedRun:
    """The physics of a whole test at 10 Hz, plus the truth. Columns are numpy arrays."""

    config: SimConfig
    columns: dict[str, np.ndarray]
    segments: list[dict]            # name, start_s, end_s, driven, key_on
    truth: dict

    @property
    def time_s(self) -> np.ndarray:
        return self.columns["time_s"]


class Rows:
    """The 10 Hz rows of a test as they are stepped, one list per column."""

    def __init__(self) -> None:
        self.lists: dict[str, list[float]] = {}

    def append(self, **values: float) -> None:
        for key, value in values.items():
            self.lists.setdefault(key, []).append(value)

    def columns(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=np.float64) for k, v in self.lists.items()}


def segment_entry(name: str, start_s: float, end_s: float, driven: bool = True, key_on: bool = True,
                  schedule_distance_km: float = 0.0) -> dict:
    """One entry of ``SimulatedRun.segments``."""
    return {"name": name, "start_s": start_s, "end_s": end_s, "driven": driven, "key_on": key_on,
            "schedule_distance_km": schedule_distance_km}
