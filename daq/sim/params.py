"""Parameters of the simulated test vehicle: a 1.0 l three-cylinder turbo GDI car with a 6-speed automatic.

Values are typical of the class (a 1.0 TSI/EcoBoost-sized engine in a 1250 kg car on a
chassis dyno); they are the simulator's ground truth, and the engine file shipped for
the post-processor (runs/sim-vehicle/engine.toml) is derived from them, as a dyno
characterization of the real engine would be.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LHV_E22_J_PER_KG = 38.92e6
FUEL_DENSITY_KG_PER_L = 0.745


def vogel_viscosity_mm2_s(t_oil_degc: np.ndarray | float) -> np.ndarray | float:
    """Kinematic viscosity of SAE 5W40 (paper eq. 3): nu = 0.15 exp(1018.74 / (125.91 + T))."""
    return 0.15 * np.exp(1018.74 / (125.91 + np.asarray(t_oil_degc, dtype=float)))


@dataclass(frozen=True, kw_only=True)
class VehicleParams:
    test_mass_kg: float = 1250.0
    rotating_mass_factor: float = 1.03
    road_load_a_n: float = 120.0        # F = A + B v + C v^2 (chassis-dyno target coefficients)
    road_load_b_n_per_mps: float = 1.2
    road_load_c_n_per_mps2: float = 0.42
    wheel_radius_m: float = 0.31
    final_drive: float = 4.1
    gear_ratios: tuple[float, ...] = (4.15, 2.37, 1.56, 1.16, 0.86, 0.69)
    gear_efficiency: float = 0.94
    upshift_kmh: tuple[float, ...] = (17.0, 29.0, 41.0, 54.0, 67.0)  # 1->2 ... 5->6 at light pedal
    shift_hysteresis_kmh: float = 5.0
    tc_capacity_k0: float = 210.0        # rpm / sqrt(Nm) at stall
    tc_stall_torque_ratio: float = 2.0
    tc_coupling_speed_ratio: float = 0.87
    tcc_lockup_min_gear: int = 3
    tcc_lockup_min_kmh: float = 28.0
    tcc_locked_slip_rpm: float = 20.0
    max_brake_force_n: float = 12000.0


@dataclass(frozen=True, kw_only=True)
class EngineParams:
    displacement_m3: float = 0.999e-3
    cylinders: int = 3
    idle_rpm: float = 800.0
    max_rpm: float = 6200.0
    fuel_cut_min_rpm: float = 1100.0
    # Full-load torque curve (rpm -> Nm).
    full_load_rpm: tuple[float, ...] = (800, 1000, 1500, 2000, 3500, 4500, 5500, 6200)
    full_load_nm: tuple[float, ...] = (90, 115, 170, 200, 200, 190, 175, 150)
    # Hot FMEP over speed at the reference oil temperature, from a motoring test: a + b n + c n^2.
    fmep_a_bar: float = 1.0
    fmep_b_bar_per_krpm: float = 0.11
    fmep_c_bar_per_krpm2: float = 0.028
    fmep_reference_oil_degc: float = 90.0
    viscosity_exponent: float = 0.25     # paper's i (0.19 - 0.30)
    # Net indicated efficiency at MBT with hot walls: eta_max * load factor * speed factor.
    eta_indicated_max: float = 0.415
    eta_load_scale_nm: float = 33.0
    eta_load_offset_nm: float = 6.0
    eta_speed_best_rpm: float = 2500.0
    eta_speed_penalty: float = 0.05
    # Share of fuel energy that goes into the cylinder walls when they are at the reference temperature.
    wall_heat_fraction: float = 0.27
    # Paper eq. 10: extra heat into walls colder than the reference, UA (T_ref - T_metal).
    ua_w_per_k: float = 140.0
    wall_reference_degc: float = 95.0
    # Efficiency lost to spark retard from MBT (deg -> fraction): a measured curve of the class.
    retard_deg: tuple[float, ...] = (0, 5, 10, 15, 20, 25, 30, 35)
    retard_eta_loss: tuple[float, ...] = (0.0, 0.01, 0.04, 0.085, 0.15, 0.23, 0.32, 0.41)
    evo_hot_deg: float = -40.0           # exhaust valve opening, deg from BDC (negative = before)
    # Catalyst heating after a cold start (the ECU's calibration, daq/sim/ecu/calibration.py, can override
    # every cat_heat_* value and the two cold-start amplitudes below).
    cat_heat_enable: float = 1.0
    cat_heat_max_coolant_degc: float = 45.0
    cat_heat_duration_s_at_25c: float = 80.0
    cat_heat_duration_s_per_k_colder: float = 0.8
    cat_heat_retard_deg: float = 23.0
    cat_heat_evo_advance_deg: float = 12.0
    cat_heat_ramp_s: float = 10.0
    # Amplitudes of the cold-start effects raised_idle and cold_enrichment (daq/sim/vehicle/effects.py).
    idle_raise_cold_rpm: float = 380.0
    cold_enrich_factor: float = 0.10
    # gearbox_oil_drag: the gearbox's spin loss at 80 degC ATF, growing with the ATF's viscosity to this power
    # (a fluid and an exponent of the simulator's own, not the residual loop's candidate's).
    gearbox_drag_warm_nm: float = 2.5
    gearbox_drag_exponent: float = 0.6
    # post_injection (outside the residual loop's library): a late injection after the main one while the
    # catalyst heats, this share of the main fuel, for this long after a cold start (its end ramped).
    post_injection_fraction: float = 0.05
    post_injection_s: float = 90.0
    # ECU's injector-based fuel estimate: reads low, as real ones do.
    injector_estimate_bias: float = -0.032
    injector_estimate_noise: float = 0.004
    # Richer physics than the paper (SimConfig.physics; inert unless switched on by name).
    # film_temperature: the oil film in bearings and on the liner runs between sump and metal, plus shear heating.
    film_metal_weight: float = 0.5          # T_film = T_sump + w (T_metal - T_sump) + s n/1000
    film_shear_k_per_krpm: float = 2.0
    # partly_viscous_friction: only this share of hot FMEP scales with viscosity (the rest is boundary/mixed).
    viscous_fraction: float = 0.6
    # nonlinear_evo: expansion work lost to early EVO, polytropic expansion from TDC (slider crank, no conrod).
    compression_ratio: float = 10.5
    expansion_polytropic: float = 1.30
    # cold_mbt_shift: MBT moves earlier in a cold chamber; the ECU's IgnAngleMbt is its hot table.
    mbt_cold_shift_deg_per_k: float = 0.10
    mbt_shift_warm_coolant_degc: float = 90.0
    base_electrical_load_a: float = 22.0
    alternator_efficiency: float = 0.55
    system_voltage_v: float = 14.2


@dataclass(frozen=True, kw_only=True)
class ThermalParams:
    metal_j_per_k: float = 33_000.0
    coolant_j_per_k: float = 11_000.0      # the small loop before the thermostat opens
    oil_j_per_k: float = 13_000.0
    trans_oil_j_per_k: float = 9_000.0
    metal_to_coolant_w_per_k: float = 700.0
    metal_to_oil_w_per_k: float = 60.0
    metal_to_ambient_w_per_k: float = 6.0
    oil_to_ambient_w_per_k: float = 4.0
    oil_to_ambient_w_per_k_per_mps: float = 1.6
    coolant_to_ambient_w_per_k: float = 3.0
    trans_oil_to_coolant_w_per_k: float = 25.0
    trans_oil_to_ambient_w_per_k: float = 3.0
    friction_heat_to_oil: float = 0.45     # the rest of the friction heat goes into the metal
    thermostat_open_degc: float = 87.0
    thermostat_full_degc: float = 95.0
    radiator_w_per_k_full: float = 900.0
    radiator_w_per_k_per_mps: float = 35.0
    soak_convection_factor: float = 1.6    # hot engine off in still air: convection to the test cell
    coolant_sensor_tau_s: float = 3.0


@dataclass(frozen=True, kw_only=True)
class DriverParams:
    kp_n_per_mps: float = 2600.0
    ki_n_per_m: float = 500.0
    lookahead_s: float = 1.0
    speed_noise_mps: float = 0.12
    noise_correlation_s: float = 4.0


@dataclass(frozen=True)
class VehicleModel:
    """Everything that defines the simulated car."""

    vehicle: VehicleParams = field(default_factory=VehicleParams)
    engine: EngineParams = field(default_factory=EngineParams)
    thermal: ThermalParams = field(default_factory=ThermalParams)
    driver: DriverParams = field(default_factory=DriverParams)
