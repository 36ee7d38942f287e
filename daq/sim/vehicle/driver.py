"""The driver on the chassis dyno: follows the trace with feed-forward on its acceleration, PI on the
speed error, and a small, slowly wandering error of their own."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from daq.sim.params import DriverParams
from daq.sim.vehicle.body import Body


class SpeedWander:
    """The driver's speed error: an Ornstein-Uhlenbeck process, started afresh on every trace."""

    def __init__(self, rng: np.random.Generator, sigma: float, tau_s: float) -> None:
        self.rng, self.sigma, self.tau = rng, sigma, tau_s
        self.x = 0.0

    def step(self, dt: float) -> float:
        a = math.exp(-dt / self.tau)
        self.x = a * self.x + self.sigma * math.sqrt(1.0 - a * a) * float(self.rng.standard_normal())
        return self.x


@dataclass(slots=True)
class Request:
    """What the driver asks for in one step."""

    trace_mps: float  # the trace's speed at the end of the step
    force_n: float    # at the wheels; negative: brake
    stopped: bool     # the trace stands and so does the car: hold it at rest


class Driver:
    def __init__(self, p: DriverParams, body: Body, rng: np.random.Generator) -> None:
        self.p, self.body, self.rng = p, body, rng
        self.integral = 0.0
        self.new_trace()

    def key_on(self) -> None:
        self.integral = 0.0

    def new_trace(self) -> None:
        self.wander = SpeedWander(self.rng, self.p.speed_noise_mps, self.p.noise_correlation_s)

    def request(self, trace_t: np.ndarray, trace_v: np.ndarray, t_s: float, dt_s: float) -> Request:
        """The wheel force for the step from ``t_s`` (seconds into the trace) to ``t_s + dt_s``."""
        p, body = self.p, self.body
        v_sched = float(np.interp(t_s + dt_s, trace_t, trace_v))
        v_ahead = float(np.interp(t_s + p.lookahead_s, trace_t, trace_v))
        wander = self.wander.step(dt_s) if v_sched > 0.5 else 0.0
        v_target = max(v_sched + wander, 0.0)
        v = body.v_mps
        error = v_target - v
        a_ff = (v_ahead - v_sched) / max(p.lookahead_s - dt_s, dt_s)
        self.integral = min(max(self.integral + error * dt_s, -2.0), 2.0)
        force = body.mass_eff_kg * a_ff + body.road_load_n(max(v, v_target)) + p.kp_n_per_mps * error \
            + p.ki_n_per_m * self.integral
        stopped = v_sched <= 0.01 and v < 0.3
        if stopped:
            force = min(force, 0.0)
            self.integral = 0.0
        return Request(v_sched, force, stopped)
