"""A motoring test on the engine dyno: the engine driven with the fuel cut, its oil and coolant held by
conditioning units, first at a cold and then at a hot setting, through the same speed steps at each.

With no combustion the brake torque the ECU publishes (EMS_EngTorqueAct) is minus the friction
torque. The simulated engine has no separate pumping loss: its FMEP_hot is the whole motoring
FMEP (pumping included), as a motoring test measures it. The friction ratio of the two settings
at one speed is what fixes the share of friction that scales with viscosity
(``postproc fit-motoring``). On the bench there is no radiator and no gearbox: the units replace
the cooling circuit, so the heat balance is this module's own, with the car's thermal masses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from daq.sim.run import DT_S, MOTORING_CYCLE, TRUTH_STAGES, Rows, SimulatedRun, segment_entry
from daq.sim.truth import build_truth
from daq.sim.vehicle.car import Car
from daq.sim.vehicle.engine import rad_per_s
from daq.sim.vehicle.thermal import CoolantSensor, ThermalState

OIL_UNIT_W_PER_K, COOLANT_UNIT_W_PER_K = 4000.0, 6000.0  # the units' loop gain: they hold within ~1 K
UNIT_MAX_W = 12_000.0                                     # heater / chiller capacity of each unit
TORQUE_RIPPLE_NM = 0.3  # the dyno's speed control shakes the torque a little (and dithers its 0.25 Nm step)


@dataclass(frozen=True)
class MotoringSchedule:
    """The test bed's programme; ``settle_s`` at the first speed after each new setting lets the units
    bring oil, coolant and metal there before the speed steps start."""

    settings_degc: tuple[float, ...] = (40.0, 90.0)
    speeds_rpm: tuple[float, ...] = (1000.0, 1500.0, 2000.0, 2500.0, 3000.0)
    dwell_s: float = 30.0
    settle_s: float = 400.0
    ramp_s: float = 2.0  # the dyno ramps from one speed to the next


def _steps(schedule: MotoringSchedule) -> list[tuple[float, float, float, bool]]:
    """(setting degC, speed rpm, duration s, is a measured step) in test order."""
    steps = []
    for setting in schedule.settings_degc:
        steps.append((setting, schedule.speeds_rpm[0], schedule.settle_s, False))
        steps += [(setting, rpm, schedule.dwell_s, True) for rpm in schedule.speeds_rpm]
    return steps


def _unit_w(setting_degc: float, t_degc: float, w_per_k: float) -> float:
    return float(np.clip(w_per_k * (setting_degc - t_degc), -UNIT_MAX_W, UNIT_MAX_W))


def motoring_test(car: Car, schedule: MotoringSchedule = MotoringSchedule()) -> SimulatedRun:
    """Run the programme on ``car``'s engine from a cold-conditioned start; the truth gets the
    engine's true viscous fraction and exponent under ``truth["motoring"]``."""
    first = schedule.settings_degc[0]
    # No gearbox on the bench: its oil stays at ambient.
    car.state = ThermalState(first, first, first, car.config.ambient_degc)
    car.sensor = CoolantSensor(first, car.config.model.thermal.coolant_sensor_tau_s)
    rows = Rows()
    k, rpm, plateaus = 0, 0.0, []
    for setting, target_rpm, duration_s, measured in _steps(schedule):
        start_rpm, start_s = rpm, k * DT_S
        for j in range(int(round(duration_s / DT_S))):
            rpm = start_rpm + (target_rpm - start_rpm) * min((j + 1) * DT_S / schedule.ramp_s, 1.0)
            _step(car, rows, k * DT_S, setting, rpm)
            k += 1
        if measured:
            plateaus.append({"setting_degc": setting, "speed_rpm": target_rpm, "start_s": start_s, "end_s": k * DT_S})
    columns = rows.columns()
    segments = [segment_entry(MOTORING_CYCLE, 0.0, k * DT_S)]
    truth = build_truth(car.config, columns, segments, car.rng)
    truth["motoring"] = _motoring_truth(car, schedule, plateaus)
    return SimulatedRun(car.config, columns, segments, truth)


def _step(car: Car, rows: Rows, t: float, setting: float, rpm: float) -> None:
    """One step at ``rpm``: friction heats metal and oil, the units pull oil and coolant to ``setting``."""
    eng, tp, s, ambient = car.engine, car.config.model.thermal, car.state, car.config.ambient_degc
    ep = eng.p
    omega = rad_per_s(rpm)
    tau_f = eng.friction_nm(rpm, s.oil_degc, s.metal_degc)
    torque = -tau_f + TORQUE_RIPPLE_NM * float(car.rng.standard_normal())
    friction_w = tau_f * omega
    q_metal_coolant = tp.metal_to_coolant_w_per_k * (s.metal_degc - s.coolant_degc)
    q_metal_oil = tp.metal_to_oil_w_per_k * (s.metal_degc - s.oil_degc)
    q_metal_amb = tp.metal_to_ambient_w_per_k * (s.metal_degc - ambient)
    q_oil_amb = tp.oil_to_ambient_w_per_k * (s.oil_degc - ambient)
    q_coolant_amb = tp.coolant_to_ambient_w_per_k * (s.coolant_degc - ambient)
    q_oil_unit = _unit_w(setting, s.oil_degc, OIL_UNIT_W_PER_K)
    q_coolant_unit = _unit_w(setting, s.coolant_degc, COOLANT_UNIT_W_PER_K)
    to_oil = tp.friction_heat_to_oil * friction_w
    to_metal = friction_w - to_oil - q_metal_coolant - q_metal_oil - q_metal_amb
    s.metal_degc += to_metal * DT_S / tp.metal_j_per_k
    s.coolant_degc += (q_metal_coolant - q_coolant_amb + q_coolant_unit) * DT_S / tp.coolant_j_per_k
    s.oil_degc += (to_oil + q_metal_oil - q_oil_amb + q_oil_unit) * DT_S / tp.oil_j_per_k
    car.sensor.step(s.coolant_degc, DT_S)
    mbt = eng.mbt_advance_deg(rpm, 0.0)
    rows.append(
        time_s=t, engine_on=1.0, segment=0.0, t_since_key_on_s=t, target_speed_mps=0.0,
        speed_mps=0.0, distance_m=0.0, gear=0.0, tcc_state=0.0, engine_rpm=rpm, turbine_rpm=0.0,
        torque_nm=torque, pedal=0.0, brake=0.0, idle=0.0, fuel_cut=1.0, fuel_g_s=0.0, fuel_energy_w=0.0,
        brake_power_w=torque * omega, friction_w=friction_w, alternator_extra_w=0.0, wall_heat_w=0.0,
        exhaust_w=0.0, tc_loss_w=0.0, gear_loss_w=0.0,
        rejected_w=q_metal_amb + q_oil_amb + q_coolant_amb - q_oil_unit - q_coolant_unit,
        metal_degc=s.metal_degc, coolant_degc=s.coolant_degc, coolant_sensor_degc=car.sensor.degc,
        oil_degc=s.oil_degc, trans_oil_degc=s.trans_oil_degc, ign_mbt_deg=mbt, ign_act_deg=mbt,
        evo_deg=ep.evo_hot_deg, cat_heat=0.0, lambda_act=1.0, alternator_a=ep.base_electrical_load_a,
        battery_v=ep.system_voltage_v, map_kpa=25.0, wheel_w=0.0, service_brake_w=0.0, road_w=0.0,
        **{f"stage_{name}": 0.0 for name in TRUTH_STAGES},
    )


def _motoring_truth(car: Car, schedule: MotoringSchedule, plateaus: list[dict]) -> dict:
    eng, ep = car.engine, car.engine.p
    return {
        "viscous_fraction": ep.viscous_fraction if "partly_viscous_friction" in eng.physics else 1.0,
        "viscosity_exponent": ep.viscosity_exponent, "film_temperature": "film_temperature" in eng.physics,
        "fmep_reference_oil_degc": ep.fmep_reference_oil_degc, "settings_degc": list(schedule.settings_degc),
        "speeds_rpm": list(schedule.speeds_rpm), "dwell_s": schedule.dwell_s, "settle_s": schedule.settle_s,
        "pumping": "not modelled apart: FMEP_hot is the whole motoring FMEP", "plateaus": plateaus}
