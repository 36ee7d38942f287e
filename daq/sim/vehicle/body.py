"""The car's longitudinal motion on the chassis dyno: test mass, road load, service brakes."""

from __future__ import annotations

from dataclasses import dataclass

from daq.sim.params import VehicleParams


@dataclass(slots=True)
class Motion:
    """One step's forces and the mean speed over it (what the energy balance integrates)."""

    v_mid_mps: float
    brake_n: float
    road_n: float


class Body:
    """Speed and distance since key-on, advanced by the wheel force the powertrain delivers."""

    def __init__(self, p: VehicleParams) -> None:
        self.p = p
        self.mass_eff_kg = p.test_mass_kg * p.rotating_mass_factor
        self.v_mps = 0.0
        self.distance_m = 0.0

    def key_on(self) -> None:
        self.v_mps = 0.0
        self.distance_m = 0.0

    def road_load_n(self, v: float) -> float:
        p = self.p
        if v <= 0.01:
            return 0.0
        return p.road_load_a_n + p.road_load_b_n_per_mps * v + p.road_load_c_n_per_mps2 * v * v

    def advance(self, dt_s: float, wheel_n: float, request_n: float, stopped: bool) -> Motion:
        """Brakes take what the wheels deliver beyond the request and hold a stopped car at rest."""
        v, m = self.v_mps, self.mass_eff_kg
        brake_n = max(wheel_n - request_n, 0.0) if (request_n < wheel_n) else 0.0
        road_n = self.road_load_n(v)
        v_new = v + (wheel_n - brake_n - road_n) / m * dt_s
        if v_new < 0.0 or (stopped and v_new < v):
            # Brakes hold the car at (or bring it to) rest: only the force needed is used.
            v_new = 0.0 if stopped or v_new < 0.0 else v_new
            brake_n = max(wheel_n - road_n - (v_new - v) * m / dt_s, 0.0)
        v_mid = 0.5 * (v + v_new)
        self.v_mps = v_new
        self.distance_m += v_mid * dt_s
        return Motion(v_mid, brake_n, road_n)
