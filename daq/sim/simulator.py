"""Run a simulated test: build the car from a ``SimConfig``, run the procedure its cycle names and
keep the ground truth beside the 10 Hz rows (``daq.sim.run``)."""

from __future__ import annotations

from daq.sim.cycles import cycle_of, schedule
from daq.sim.procedures.drive import ChassisDyno
from daq.sim.procedures.dyno import dyno_warmup
from daq.sim.procedures.motoring import motoring_test
from daq.sim.run import DYNO_CYCLE, MOTORING_CYCLE, Rows, SimConfig, SimulatedRun, segment_entry
from daq.sim.truth import build_truth
from daq.sim.vehicle.car import Car

__all__ = ["DYNO_CYCLE", "MOTORING_CYCLE", "SimConfig", "SimulatedRun", "simulate"]


def simulate(config: SimConfig | None = None) -> SimulatedRun:
    """The whole test ``config`` describes, from a car soaked at ambient."""
    config = config or SimConfig()
    car = Car(config)
    if config.cycle == DYNO_CYCLE:
        return dyno_warmup(car)
    if config.cycle == MOTORING_CYCLE:
        return motoring_test(car)
    return _cycle_test(car)


def _cycle_test(car: Car) -> SimulatedRun:
    """A cycle's segments in turn on the chassis dyno (FTP-75: phase 1 cold, phase 2, soak, phase 3 hot)."""
    rows = Rows()
    rolls = ChassisDyno(car, rows)
    t0, segments = 0.0, []
    cycle = cycle_of(car.config.cycle, car.config.cycle_file)
    for index, segment in enumerate(schedule(cycle, car.config.soak_s, car.config.hot_repeat)):
        (rolls.drive if segment.driven else rolls.soak)(segment, t0, index)
        segments.append(segment_entry(segment.name, t0, t0 + segment.duration_s, segment.driven, segment.key_on,
                                      segment.distance_km()))
        t0 += segment.duration_s
    columns = rows.columns()
    return SimulatedRun(car.config, columns, segments, build_truth(car.config, columns, segments, car.rng, cycle))
