"""Engine and automatic gearbox between the driver's wheel force and the wheels: gear, converter or
lock-up, engine speed and torque, full load, fuel cut, and the gearbox's losses."""

from __future__ import annotations

from dataclasses import dataclass

from daq.sim.params import VehicleParams
from daq.sim.vehicle.effects import Demands
from daq.sim.vehicle.engine import Engine, rad_per_s
from daq.sim.vehicle.thermal import ThermalState
from daq.sim.vehicle.transmission import Transmission

KMH_PER_MPS = 3.6


@dataclass(slots=True)
class OperatingPoint:
    """Engine and gearbox in one step; torques in Nm, speeds in rpm."""

    gear: int
    engine_rpm: float
    turbine_rpm: float
    engine_nm: float     # brake torque at the crank (negative: dragged)
    turbine_nm: float
    friction_nm: float
    alternator_nm: float  # the extra alternator current's load
    hidden_nm: float      # the crank load no recorded signal shows
    drag_nm: float        # the gearbox's spin loss, carried by the crank (gearbox_oil_drag)
    full_load_nm: float
    locked: bool
    fuel_cut: bool

    @property
    def omega(self) -> float:
        return rad_per_s(self.engine_rpm)


class Powertrain:
    def __init__(self, engine: Engine, transmission: Transmission, vehicle: VehicleParams) -> None:
        self.engine, self.transmission, self.vehicle = engine, transmission, vehicle

    def operate(self, force_n: float, v_mps: float, demands: Demands, s: ThermalState) -> OperatingPoint:
        """The operating point that delivers ``force_n`` at the wheels at ``v_mps`` (or comes as close as
        full load, idle and the open converter allow)."""
        eng, ep, tr = self.engine, self.engine.p, self.transmission
        speed_kmh = v_mps * KMH_PER_MPS
        gear = tr.select_gear(speed_kmh, min(max(force_n / 3500.0, 0.0), 1.0))
        n_t = tr.turbine_rpm(v_mps)
        locked = tr.lockup_allowed(speed_kmh, demands.lockup_inhibited)
        n_e, tau_e, tau_t = self._speed_and_torque(locked, n_t, tr.turbine_torque_nm(force_n), demands.idle_rpm)
        omega = rad_per_s(n_e)
        tau_alt = ep.system_voltage_v * demands.alternator_extra_a / ep.alternator_efficiency / omega
        tau_hidden = demands.hidden_crank_w / omega
        tau_drag = demands.gearbox_drag_nm
        tau_f = eng.friction_nm(n_e, s.oil_degc, s.metal_degc)
        full = eng.full_load_nm(n_e)
        if tau_e > full:
            tau_e = full
            tau_t = full if locked else tr.pump_torque_nm(n_e, n_t)[1] * full / max(tau_e, 1e-9)
        drag = -(tau_f + tau_alt + tau_hidden + tau_drag)
        fuel_cut = False
        if locked and tau_e < drag * 0.6 and n_e > ep.fuel_cut_min_rpm:
            fuel_cut = True
            tau_e = tau_t = drag
        elif tau_e < drag * 0.6:
            tau_e = tau_t = max(tau_e, drag * 0.6)  # the driver lifts off; brakes do the rest
        return OperatingPoint(gear, n_e, n_t, tau_e, tau_t, tau_f, tau_alt, tau_hidden, tau_drag, full, locked,
                              fuel_cut)

    def _speed_and_torque(self, locked: bool, n_t: float, tau_t_needed: float,
                          idle_rpm: float) -> tuple[float, float, float]:
        """(engine rpm, engine Nm, turbine Nm) through the locked clutch or the open converter."""
        tr, ep = self.transmission, self.engine.p
        if locked:
            n_e = min(max(n_t + self.vehicle.tcc_locked_slip_rpm, idle_rpm), ep.max_rpm)
            return n_e, tau_t_needed, tau_t_needed
        n_e = tr.solve_open_converter(n_t, tau_t_needed) if tau_t_needed > 0.0 else 0.0
        if n_e < idle_rpm:
            n_e = idle_rpm
        if n_e <= n_t:  # coasting with an open converter: the engine idles, nearly unloaded
            return max(n_t, idle_rpm), 0.0, 0.0
        tau_e, tau_t = tr.pump_torque_nm(n_e, n_t)
        return n_e, tau_e, tau_t

    def wheel_force_n(self, op: OperatingPoint) -> float:
        return self.transmission.wheel_force_n(op.turbine_nm) if (op.locked or op.turbine_nm != 0.0) else 0.0

    def gearbox_losses_w(self, op: OperatingPoint) -> tuple[float, float]:
        """(converter slip, gear mesh and spin loss) heat into the gearbox oil."""
        vp = self.vehicle
        tau_e, tau_t, n_t = op.engine_nm, op.turbine_nm, op.turbine_rpm
        if not op.locked:
            tc_loss_w = max(tau_e * op.omega - tau_t * rad_per_s(n_t), 0.0)
        else:
            tc_loss_w = tau_e * rad_per_s(vp.tcc_locked_slip_rpm) if tau_e > 0 else 0.0
        gear_loss_w = abs(tau_t * rad_per_s(n_t)) * (1.0 - vp.gear_efficiency) + op.drag_nm * op.omega
        return tc_loss_w, gear_loss_w
