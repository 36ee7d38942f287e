"""A test on the chassis dyno: the driver follows each driven segment's trace from key-on, the engine
is off through a soak, and every 10 Hz step goes driver -> effects -> powertrain -> body ->
ignition and fuel -> thermal -> row."""

from __future__ import annotations

from dataclasses import dataclass

from daq.sim.cycles import Segment
from daq.sim.params import LHV_E22_J_PER_KG
from daq.sim.run import DT_S, TRUTH_STAGES, Rows
from daq.sim.vehicle.body import Body, Motion
from daq.sim.vehicle.car import Car
from daq.sim.vehicle.combustion import Fuel, Ignition, fuel, ignition
from daq.sim.vehicle.driver import Driver, Request
from daq.sim.vehicle.effects import Demands, EffectContext, demands
from daq.sim.vehicle.powertrain import OperatingPoint, Powertrain
from daq.sim.vehicle.thermal import ENGINE_OFF, HeatInput

# Columns that are 0 with the engine off.
_OFF_ZERO = ("speed_mps", "distance_m", "gear", "tcc_state", "engine_rpm", "turbine_rpm", "torque_nm", "pedal",
             "brake", "idle", "fuel_cut", "fuel_g_s", "fuel_energy_w", "brake_power_w", "friction_w",
             "alternator_extra_w", "wall_heat_w", "exhaust_w", "tc_loss_w", "gear_loss_w", "ign_act_deg",
             "ign_mbt_deg", "evo_deg", "cat_heat", "alternator_a", "map_kpa", "target_speed_mps", "wheel_w",
             "service_brake_w", "road_w", "t_since_key_on_s") + tuple(f"stage_{name}" for name in TRUTH_STAGES)


@dataclass(frozen=True, kw_only=True)
class _Step:
    """One driven step's results, what its row is made of."""

    t: float
    index: int
    t_key: float
    request: Request
    wanted: Demands
    op: OperatingPoint
    wheel_n: float
    motion: Motion
    ign: Ignition
    burned: Fuel
    tc_loss_w: float
    gear_loss_w: float
    rejected_w: float


class ChassisDyno:
    """The car on the rolls, one segment at a time; its rows go to ``rows``."""

    def __init__(self, car: Car, rows: Rows) -> None:
        model = car.config.model
        self.car, self.rows = car, rows
        self.body = Body(model.vehicle)
        self.driver = Driver(model.driver, self.body, car.rng)
        self.powertrain = Powertrain(car.engine, car.transmission, model.vehicle)
        self.key_on_s = 0.0
        self.key_on_coolant_degc = car.state.coolant_degc
        self.heating_s = 0.0

    def soak(self, segment: Segment, t0: float, index: int) -> None:
        car = self.car
        for k in range(int(round(segment.duration_s / DT_S))):
            flows = car.thermal.step(car.state, DT_S, car.config.ambient_degc, ENGINE_OFF)
            self._off_row(t0 + k * DT_S, index, flows.rejected_w)

    def drive(self, segment: Segment, t0: float, index: int) -> None:
        car = self.car
        if segment.time_s is None or segment.speed_mps is None:
            raise ValueError(f"segment {segment.name} is a soak: nothing to drive")
        self.driver.new_trace()
        if segment.key_on:
            self._key_on(t0)
        for k in range(int(round(segment.duration_s / DT_S))):
            t_seg = k * DT_S
            t_key = t0 + t_seg - self.key_on_s
            request = self.driver.request(segment.time_s, segment.speed_mps, t_seg, DT_S)
            s = car.state
            ctx = EffectContext(t_key, s.coolant_degc, s.oil_degc, s.trans_oil_degc, self.key_on_coolant_degc,
                                car.config.ambient_degc)
            wanted = demands(car.effects, ctx, car.engine.p.idle_rpm)
            op = self.powertrain.operate(request.force_n, self.body.v_mps, wanted, s)
            wheel_n = self.powertrain.wheel_force_n(op)
            motion = self.body.advance(DT_S, wheel_n, request.force_n, request.stopped)
            ign = ignition(car.engine, op, t_key, self.heating_s, s.coolant_degc)
            burned = fuel(car.engine, op, ign, wanted.lambda_target, s.metal_degc, wanted.post_injection_fraction)
            tc_loss_w, gear_loss_w = self.powertrain.gearbox_losses_w(op)
            heat = HeatInput(speed_mps=motion.v_mid_mps, wall_heat_w=burned.wall_w, friction_heat_w=burned.friction_w,
                             trans_heat_w=tc_loss_w + gear_loss_w, engine_on=True)
            flows = car.thermal.step(s, DT_S, car.config.ambient_degc, heat)
            car.sensor.step(s.coolant_degc, DT_S)
            self._drive_row(_Step(t=t0 + t_seg, index=index, t_key=t_key, request=request, wanted=wanted, op=op,
                                  wheel_n=wheel_n, motion=motion, ign=ign, burned=burned, tc_loss_w=tc_loss_w,
                                  gear_loss_w=gear_loss_w, rejected_w=flows.rejected_w))

    def _key_on(self, t0: float) -> None:
        """Engine start: a cold one (coolant below the catalyst-heating limit) heats the catalyst, unless
        the calibration switched the strategy off."""
        car, ep = self.car, self.car.engine.p
        self.key_on_coolant_degc = car.state.coolant_degc
        self.key_on_s = t0
        cold_start = ep.cat_heat_enable >= 0.5 and car.state.coolant_degc < ep.cat_heat_max_coolant_degc
        self.heating_s = car.engine.cat_heating_duration_s(car.config.ambient_degc) if cold_start else 0.0
        self.body.key_on()
        self.driver.key_on()

    def _drive_row(self, step: _Step) -> None:
        """The step's row: what the bus and the ECU will show, the energy flows and the truth's stages."""
        car, ep, s = self.car, self.car.engine.p, self.car.state
        request, wanted, op, motion = step.request, step.wanted, step.op, step.motion
        ign, burned, wheel_n = step.ign, step.burned, step.wheel_n
        at_idle = op.engine_rpm <= wanted.idle_rpm + 1.0 and not op.locked and request.force_n <= wheel_n + 1.0
        tcc_state = 2.0 if op.locked else (1.0 if op.turbine_rpm > 0.7 * op.engine_rpm else 0.0)
        load = (op.engine_nm + op.friction_nm) / max(op.full_load_nm + op.friction_nm, 1.0)
        v_mid = motion.v_mid_mps
        self.rows.append(
            time_s=step.t, engine_on=1.0, segment=float(step.index), t_since_key_on_s=step.t_key,
            target_speed_mps=request.trace_mps, speed_mps=v_mid, distance_m=self.body.distance_m,
            gear=float(op.gear), tcc_state=tcc_state, engine_rpm=op.engine_rpm, turbine_rpm=op.turbine_rpm,
            torque_nm=op.engine_nm, pedal=0.0 if (op.fuel_cut or at_idle) else min(max(load, 0.0), 1.0),
            brake=1.0 if motion.brake_n > 1.0 else 0.0, idle=1.0 if at_idle else 0.0,
            fuel_cut=1.0 if op.fuel_cut else 0.0, fuel_g_s=burned.fuel_w / LHV_E22_J_PER_KG * 1e3,
            fuel_energy_w=burned.fuel_w, brake_power_w=burned.brake_w, friction_w=burned.friction_w,
            alternator_extra_w=burned.alternator_w, wall_heat_w=burned.wall_w, exhaust_w=burned.exhaust_w,
            tc_loss_w=step.tc_loss_w, gear_loss_w=step.gear_loss_w, rejected_w=step.rejected_w,
            wheel_w=wheel_n * v_mid, service_brake_w=motion.brake_n * v_mid, road_w=motion.road_n * v_mid,
            metal_degc=s.metal_degc, coolant_degc=s.coolant_degc, coolant_sensor_degc=car.sensor.degc,
            oil_degc=s.oil_degc, trans_oil_degc=s.trans_oil_degc,
            ign_mbt_deg=ign.mbt_deg, ign_act_deg=ign.mbt_deg - ign.retard_deg,
            evo_deg=ep.evo_hot_deg - ign.evo_advance_deg, cat_heat=1.0 if ign.heating_weight > 0.0 else 0.0,
            lambda_act=wanted.lambda_target, alternator_a=ep.base_electrical_load_a + wanted.alternator_extra_a,
            battery_v=ep.system_voltage_v, map_kpa=25.0 + 175.0 * min(max(load, 0.0), 1.0),
            **{f"stage_{name}": value for name, value in burned.stages.items()},
        )

    def _off_row(self, t: float, index: int, rejected_w: float) -> None:
        """A soak step's row: the engine and the bus are off, the car cools, the sensor follows."""
        car, s = self.car, self.car.state
        car.sensor.step(s.coolant_degc, DT_S)
        values = dict.fromkeys(_OFF_ZERO, 0.0)
        values.update(lambda_act=1.0, battery_v=12.4, map_kpa=98.0, tcc_state=0.0,
                      evo_deg=car.config.model.engine.evo_hot_deg)
        self.rows.append(time_s=t, engine_on=0.0, segment=float(index), metal_degc=s.metal_degc,
                         coolant_degc=s.coolant_degc, coolant_sensor_degc=car.sensor.degc, oil_degc=s.oil_degc,
                         trans_oil_degc=s.trans_oil_degc, rejected_w=rejected_w, **values)
