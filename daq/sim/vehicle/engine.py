"""The engine's physics: friction from oil viscosity, indicated efficiency, spark and EVO losses, fuel.

Fuel power is built so that the paper's decomposition is exact on this engine's terms:

    fuel_W = (tau_brake + tau_friction + tau_extra) * omega
             / (eta_indicated(n, tau_indicated) * eta_spark(retard) * eta_evo(advance))
             + UA * (T_wall_ref - T_metal)                      (paper eq. 10's heat term)

with tau_friction = FMEP_hot(n) (nu(T_oil)/nu(T_ref))^i Vd / (4 pi)  (paper eqs. 1-3), so
the hot brake map is fuel(n, tau) with T_oil = T_ref, no retard and walls at T_ref.
Scalar math on floats: the simulator calls these ~10^5 times per run.
"""

from __future__ import annotations

import math
from bisect import bisect_right

from coldphase.errors import BadInputError
from daq.sim.params import LHV_E22_J_PER_KG, EngineParams

PA_PER_BAR = 1e5
# Richer physics than the paper's, each switched on by name (SimConfig.physics); all off = the paper's engine.
PHYSICS = ("film_temperature", "partly_viscous_friction", "nonlinear_evo", "cold_mbt_shift")


def interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Linear interpolation, held constant beyond the ends."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    k = bisect_right(xs, x) - 1
    f = (x - xs[k]) / (xs[k + 1] - xs[k])
    return ys[k] + f * (ys[k + 1] - ys[k])


def viscosity_mm2_s(t_oil_degc: float) -> float:
    """SAE 5W40, paper eq. 3."""
    return 0.15 * math.exp(1018.74 / (125.91 + t_oil_degc))


def rad_per_s(rpm: float) -> float:
    return rpm * math.pi / 30.0


def expansion_work_fraction(crank_deg_atdc: float, compression_ratio: float, polytropic: float) -> float:
    """Share of the expansion work from TDC to BDC done by ``crank_deg_atdc``: p V^k = const from the
    clearance volume, V/Vc = 1 + (r - 1)(1 - cos theta)/2, W(theta) ~ 1 - (Vc/V)^(k-1)."""
    def done(theta_deg: float) -> float:
        v = 1.0 + 0.5 * (compression_ratio - 1.0) * (1.0 - math.cos(math.radians(theta_deg)))
        return 1.0 - v ** (1.0 - polytropic)
    return done(crank_deg_atdc) / done(180.0)


class Engine:
    def __init__(self, p: EngineParams, physics: tuple[str, ...] = ()) -> None:
        unknown = [name for name in physics if name not in PHYSICS]
        if unknown:
            raise BadInputError(f"unknown physics {unknown[0]!r}; known: {', '.join(PHYSICS)}")
        self.p = p
        self.physics = frozenset(physics)
        self.nm_per_bar = PA_PER_BAR * p.displacement_m3 / (4.0 * math.pi)
        self.nu_reference = viscosity_mm2_s(p.fmep_reference_oil_degc)

    def full_load_nm(self, rpm: float) -> float:
        return interp(rpm, self.p.full_load_rpm, self.p.full_load_nm)

    def fmep_hot_bar(self, rpm: float) -> float:
        k = rpm / 1000.0
        return self.p.fmep_a_bar + self.p.fmep_b_bar_per_krpm * k + self.p.fmep_c_bar_per_krpm2 * k * k

    def friction_factor(self, t_oil_degc: float) -> float:
        """FMEP / FMEP_hot = (nu / nu_hot)^i (paper eq. 2)."""
        return (viscosity_mm2_s(t_oil_degc) / self.nu_reference) ** self.p.viscosity_exponent

    def film_degc(self, rpm: float, t_oil_degc: float, t_metal_degc: float) -> float:
        """Oil-film temperature (film_temperature): between sump and metal, plus shear heating."""
        p = self.p
        return t_oil_degc + p.film_metal_weight * (t_metal_degc - t_oil_degc) + p.film_shear_k_per_krpm * rpm / 1e3

    def friction_factor_rich(self, rpm: float, t_oil_degc: float, t_metal_degc: float) -> float:
        """FMEP / FMEP_hot with the richer physics switched on: the viscosity at the film temperature
        against the film's at the reference motoring test (sump at reference, metal at the wall
        reference), and only ``viscous_fraction`` of it scaling with viscosity."""
        p = self.p
        if "film_temperature" in self.physics:
            t_ref = self.film_degc(rpm, p.fmep_reference_oil_degc, p.wall_reference_degc)
            ratio = (viscosity_mm2_s(self.film_degc(rpm, t_oil_degc, t_metal_degc)) / viscosity_mm2_s(t_ref)) \
                ** p.viscosity_exponent
        else:
            ratio = self.friction_factor(t_oil_degc)
        if "partly_viscous_friction" in self.physics:
            ratio = 1.0 - p.viscous_fraction + p.viscous_fraction * ratio
        return ratio

    def friction_nm(self, rpm: float, t_oil_degc: float, t_metal_degc: float | None = None) -> float:
        if self.physics & {"film_temperature", "partly_viscous_friction"} and t_metal_degc is not None:
            return self.fmep_hot_bar(rpm) * self.friction_factor_rich(rpm, t_oil_degc, t_metal_degc) * self.nm_per_bar
        return self.fmep_hot_bar(rpm) * self.friction_factor(t_oil_degc) * self.nm_per_bar

    def hot_friction_nm(self, rpm: float) -> float:
        return self.fmep_hot_bar(rpm) * self.nm_per_bar

    def eta_indicated(self, rpm: float, tau_indicated_nm: float) -> float:
        p = self.p
        load = 1.0 - math.exp(-max(tau_indicated_nm + p.eta_load_offset_nm, 1.0) / p.eta_load_scale_nm)
        speed = 1.0 - p.eta_speed_penalty * ((rpm - p.eta_speed_best_rpm) / p.eta_speed_best_rpm) ** 2
        return p.eta_indicated_max * load * speed

    def burned_w(self, rpm: float, tau_brake_nm: float, tau_friction_nm: float, tau_extra_nm: float = 0.0) -> float:
        """Fuel power burned at MBT with hot walls for a brake torque plus friction and extra crank loads."""
        tau_ind = tau_brake_nm + tau_friction_nm + tau_extra_nm
        return tau_ind * rad_per_s(rpm) / self.eta_indicated(rpm, tau_ind)

    def wall_extra_w(self, t_metal_degc: float, wall_reference_w: float) -> float:
        """Paper eq. 10's extra heat into walls colder than the reference, UA (T_ref - T_metal); hotter
        walls take at most 80 % of the reference wall heat back."""
        p = self.p
        return max(p.ua_w_per_k * (p.wall_reference_degc - t_metal_degc), -0.8 * wall_reference_w)

    def eta_spark(self, retard_deg: float) -> float:
        """Efficiency kept under spark retard from MBT: 1 - d_eta_g (paper eq. 9, first factor)."""
        return 1.0 - interp(max(retard_deg, 0.0), self.p.retard_deg, self.p.retard_eta_loss)

    @staticmethod
    def eta_evo(evo_advance_deg: float) -> float:
        """Expansion work kept when the exhaust valve opens early: 1 - d_evvt/180 (paper eq. 9)."""
        return 1.0 - max(evo_advance_deg, 0.0) / 180.0

    def evo_kept(self, evo_advance_deg: float) -> float:
        """Expansion work kept under early EVO: the paper's linear form, or (nonlinear_evo) the
        polytropic expansion work between the early and the hot opening angle."""
        if "nonlinear_evo" not in self.physics:
            return self.eta_evo(evo_advance_deg)
        p = self.p
        theta_hot = 180.0 + p.evo_hot_deg
        done = expansion_work_fraction(theta_hot - max(evo_advance_deg, 0.0), p.compression_ratio,
                                       p.expansion_polytropic)
        return done / expansion_work_fraction(theta_hot, p.compression_ratio, p.expansion_polytropic)

    def mbt_cold_shift_deg(self, t_coolant_degc: float) -> float:
        """How much earlier the true MBT is in a cold chamber (cold_mbt_shift), 0 otherwise."""
        if "cold_mbt_shift" not in self.physics:
            return 0.0
        return self.p.mbt_cold_shift_deg_per_k * max(0.0, self.p.mbt_shift_warm_coolant_degc - t_coolant_degc)

    def mbt_advance_deg(self, rpm: float, tau_brake_nm: float) -> float:
        return 12.0 + 5.5 * rpm / 1000.0 - 0.06 * max(tau_brake_nm, 0.0)

    def hot_fuel_g_per_s(self, rpm: float, tau_brake_nm: float) -> float:
        """The hot steady-state fuel map: what a dyno measures with a warm engine at MBT."""
        tau_ind = tau_brake_nm + self.hot_friction_nm(rpm)
        if tau_ind <= 0.0:
            return 0.0
        return tau_ind * rad_per_s(rpm) / self.eta_indicated(rpm, tau_ind) / LHV_E22_J_PER_KG * 1e3

    def cat_heating_duration_s(self, ambient_degc: float) -> float:
        p = self.p
        return p.cat_heat_duration_s_at_25c + p.cat_heat_duration_s_per_k_colder * max(0.0, 25.0 - ambient_degc)

    def cat_heating_weight(self, t_since_start_s: float, duration_s: float) -> float:
        """1 while the strategy runs, ramping to 0 over its last seconds; 0 once the catalyst is lit."""
        if duration_s <= 0.0 or t_since_start_s >= duration_s:
            return 0.0
        ramp = self.p.cat_heat_ramp_s
        return min(1.0, (duration_s - t_since_start_s) / ramp)
