"""6-speed automatic with a torque converter: gear choice, converter slip, torque ratio and lock-up."""

from __future__ import annotations

import math

from daq.sim.params import VehicleParams


class Transmission:
    def __init__(self, p: VehicleParams) -> None:
        self.p = p
        self.gear = 1

    def select_gear(self, speed_kmh: float, pedal: float) -> int:
        """Shift on vehicle speed with hysteresis; a heavier pedal shifts later."""
        p = self.p
        scale = 1.0 + 0.9 * min(max(pedal, 0.0), 1.0)
        gear = self.gear
        while gear < len(p.gear_ratios) and speed_kmh > p.upshift_kmh[gear - 1] * scale:
            gear += 1
        while gear > 1 and speed_kmh < p.upshift_kmh[gear - 2] * scale - p.shift_hysteresis_kmh:
            gear -= 1
        self.gear = gear
        return gear

    def turbine_rpm(self, wheel_speed_mps: float) -> float:
        ratio = self.p.gear_ratios[self.gear - 1] * self.p.final_drive
        return wheel_speed_mps / self.p.wheel_radius_m * ratio * 30.0 / math.pi

    def turbine_torque_nm(self, wheel_force_n: float) -> float:
        """Torque the gearbox input must deliver (or, negative, absorbs) for a force at the wheels."""
        ratio = self.p.gear_ratios[self.gear - 1] * self.p.final_drive
        tau_wheel = wheel_force_n * self.p.wheel_radius_m
        if tau_wheel >= 0.0:
            return tau_wheel / ratio / self.p.gear_efficiency
        return tau_wheel / ratio * self.p.gear_efficiency

    def wheel_force_n(self, turbine_torque_nm: float) -> float:
        ratio = self.p.gear_ratios[self.gear - 1] * self.p.final_drive
        eff = self.p.gear_efficiency if turbine_torque_nm >= 0.0 else 1.0 / self.p.gear_efficiency
        return turbine_torque_nm * ratio * eff / self.p.wheel_radius_m

    def lockup_allowed(self, speed_kmh: float, inhibited: bool) -> bool:
        return not inhibited and self.gear >= self.p.tcc_lockup_min_gear and speed_kmh >= self.p.tcc_lockup_min_kmh

    # Converter characteristics (speed ratio SR = n_turbine / n_pump).
    def torque_ratio(self, sr: float) -> float:
        p = self.p
        if sr >= p.tc_coupling_speed_ratio:
            return 1.0
        return p.tc_stall_torque_ratio - (p.tc_stall_torque_ratio - 1.0) * sr / p.tc_coupling_speed_ratio

    def capacity_k(self, sr: float) -> float:
        """K factor (rpm / sqrt(Nm)): constant to the coupling point, rising to infinity at SR = 1."""
        p = self.p
        if sr <= p.tc_coupling_speed_ratio:
            return p.tc_capacity_k0
        x = min((sr - p.tc_coupling_speed_ratio) / (1.0 - p.tc_coupling_speed_ratio), 0.999)
        return p.tc_capacity_k0 / math.sqrt(1.0 - x * x)

    def pump_torque_nm(self, pump_rpm: float, turbine_rpm: float) -> tuple[float, float]:
        """(pump torque, turbine torque) of the open converter at these speeds (forward flow)."""
        sr = min(turbine_rpm / pump_rpm, 1.0) if pump_rpm > 1.0 else 0.0
        tau_pump = (pump_rpm / self.capacity_k(sr)) ** 2
        return tau_pump, tau_pump * self.torque_ratio(sr)

    def solve_open_converter(self, turbine_rpm: float, turbine_torque_nm: float) -> float:
        """Pump (engine) speed at which the open converter delivers this turbine torque."""
        lo, hi = max(turbine_rpm, 1.0), max(turbine_rpm, 1.0) + 5000.0
        for _ in range(28):
            mid = 0.5 * (lo + hi)
            if self.pump_torque_nm(mid, turbine_rpm)[1] < turbine_torque_nm:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)
