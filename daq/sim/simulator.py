"""Drive the simulated car through a test, step by step, and keep its ground truth.

The physics runs at 10 Hz (every time constant of the car is far longer); the bus
and the ECU rasters are sampled from it at their own periods by ``daq.sim.signals``.
Besides what a real car shows, every step keeps the fuel it would have burned with
each effect switched off in turn (the paper's order: lubricant, catalyst ignition,
catalyst EVVT, engine hardware, then the optional effects), which is the known answer
the post-processor is tested against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from daq.sim.cycles import Segment, schedule
from daq.sim.drivetrain import Drivetrain
from daq.sim.effects import EffectContext, make_effects
from daq.sim.engine import Engine, rad_per_s
from daq.sim.params import LHV_E22_J_PER_KG, VehicleModel
from daq.sim.thermal import ThermalModel, ThermalState

DT_S = 0.1
KMH_PER_MPS = 3.6
DYNO_CYCLE = "dyno"
MOTORING_CYCLE = "motoring"  # daq.sim.motoring: fuel cut, conditioned oil and coolant, speed steps
DYNO_RPM, DYNO_TORQUE_NM, DYNO_DURATION_S, DYNO_FAN_MPS = 2000.0, 60.0, 1500.0, 4.0

# Per-step fuel with effects added in this order; the last one is what the car burns.
TRUTH_STAGES = ("hot_map", "lubricant", "catalyst_ignition", "catalyst_evvt", "engine_hardware",
                "alternator_recharge", "exhaust_heater", "cold_enrichment")


@dataclass(frozen=True)
class SimConfig:
    cycle: str = "ftp75"
    ambient_degc: float = 25.0
    soak_s: float = 600.0
    seed: int = 1
    effects: tuple[str, ...] = ()
    viscosity_exponent: float = 0.25
    physics: tuple[str, ...] = ()  # richer physics than the paper's, daq.sim.engine.PHYSICS
    head_thermocouple: bool = False  # the lab keeps its dyno head thermocouple (TC_Ch2) on for drives too
    bag_noise_pct: float = 0.3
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


class _OrnsteinUhlenbeck:
    """The driver's small, slowly wandering speed error."""

    def __init__(self, rng: np.random.Generator, sigma: float, tau_s: float) -> None:
        self.rng, self.sigma, self.tau = rng, sigma, tau_s
        self.x = 0.0

    def step(self, dt: float) -> float:
        a = math.exp(-dt / self.tau)
        self.x = a * self.x + self.sigma * math.sqrt(1.0 - a * a) * float(self.rng.standard_normal())
        return self.x


class Simulator:
    def __init__(self, config: SimConfig) -> None:
        self.config = config
        model = config.model
        from dataclasses import replace
        self.engine = Engine(replace(model.engine, viscosity_exponent=config.viscosity_exponent), config.physics)
        self.vehicle = model.vehicle
        self.drivetrain = Drivetrain(model.vehicle)
        self.thermal = ThermalModel(model.thermal)
        self.driver = model.driver
        self.effects = make_effects(config.effects)
        self.rng = np.random.default_rng(config.seed)
        self.state = ThermalState.at(config.ambient_degc)
        self.coolant_sensor_degc = config.ambient_degc
        self.rows: dict[str, list[float]] = {}
        self._segment_index = 0

    # ------------------------------------------------------------------ helpers
    def _record(self, **values: float) -> None:
        for key, value in values.items():
            self.rows.setdefault(key, []).append(value)

    def _road_load_n(self, v: float) -> float:
        p = self.vehicle
        if v <= 0.01:
            return 0.0
        return p.road_load_a_n + p.road_load_b_n_per_mps * v + p.road_load_c_n_per_mps2 * v * v

    # ------------------------------------------------------------------ segments
    def run(self) -> SimulatedRun:
        if self.config.cycle == DYNO_CYCLE:
            return self._dyno_warmup()
        if self.config.cycle == MOTORING_CYCLE:
            from daq.sim.motoring import motoring_test
            return motoring_test(self)
        t0 = 0.0
        segments = []
        for index, segment in enumerate(schedule(self.config.cycle, self.config.soak_s)):
            self._segment_index = index
            if segment.driven:
                self._drive(segment, t0)
            else:
                self._soak(segment, t0)
            segments.append({"name": segment.name, "start_s": t0, "end_s": t0 + segment.duration_s,
                             "driven": segment.driven, "key_on": segment.key_on,
                             "schedule_distance_km": segment.distance_km()})
            t0 += segment.duration_s
        columns = {k: np.asarray(v, dtype=np.float64) for k, v in self.rows.items()}
        from daq.sim.truth import build_truth
        truth = build_truth(self.config, columns, segments, self.rng)
        return SimulatedRun(self.config, columns, segments, truth)

    def _dyno_warmup(self) -> SimulatedRun:
        """The engine alone on a dyno at 2000 rpm / 60 Nm from a cold soak, at MBT without catalyst
        heating (the paper's eta_t = const warm-up, eqs. 4-7), for fitting the viscosity exponent i."""
        eng, ep = self.engine, self.engine.p
        s = self.state
        omega = rad_per_s(DYNO_RPM)
        self._segment_index = 0
        for k in range(int(DYNO_DURATION_S / DT_S)):
            tau_f = eng.friction_nm(DYNO_RPM, s.oil_degc, s.metal_degc)
            tau_ind = DYNO_TORQUE_NM + tau_f
            burned_w = tau_ind * omega / eng.eta_indicated(DYNO_RPM, tau_ind)
            wall_ref_w = ep.wall_heat_fraction * burned_w
            wall_extra_w = max(ep.ua_w_per_k * (ep.wall_reference_degc - s.metal_degc), -0.8 * wall_ref_w)
            fuel_w = burned_w + wall_extra_w
            brake_w, friction_w = DYNO_TORQUE_NM * omega, tau_f * omega
            wall_w = wall_ref_w + wall_extra_w
            flows = self.thermal.step(s, DT_S, self.config.ambient_degc, DYNO_FAN_MPS, wall_w, friction_w, 0.0, True)
            self.coolant_sensor_degc += (s.coolant_degc - self.coolant_sensor_degc) * DT_S / \
                self.config.model.thermal.coolant_sensor_tau_s
            mbt = eng.mbt_advance_deg(DYNO_RPM, DYNO_TORQUE_NM)
            load = tau_ind / (eng.full_load_nm(DYNO_RPM) + tau_f)
            hot_w = (DYNO_TORQUE_NM + eng.hot_friction_nm(DYNO_RPM)) * omega / eng.eta_indicated(
                DYNO_RPM, DYNO_TORQUE_NM + eng.hot_friction_nm(DYNO_RPM))
            self._record(
                time_s=k * DT_S, engine_on=1.0, segment=0.0, t_since_key_on_s=k * DT_S, target_speed_mps=0.0,
                speed_mps=0.0, distance_m=0.0, gear=0.0, tcc_state=0.0, engine_rpm=DYNO_RPM, turbine_rpm=0.0,
                torque_nm=DYNO_TORQUE_NM, pedal=load, brake=0.0, idle=0.0, fuel_cut=0.0,
                fuel_g_s=fuel_w / LHV_E22_J_PER_KG * 1e3, fuel_energy_w=fuel_w, brake_power_w=brake_w,
                friction_w=friction_w, alternator_extra_w=0.0, wall_heat_w=wall_w,
                exhaust_w=fuel_w - brake_w - friction_w - wall_w, tc_loss_w=0.0, gear_loss_w=0.0,
                rejected_w=flows.rejected_w, metal_degc=s.metal_degc, coolant_degc=s.coolant_degc,
                coolant_sensor_degc=self.coolant_sensor_degc, oil_degc=s.oil_degc, trans_oil_degc=s.trans_oil_degc,
                ign_mbt_deg=mbt, ign_act_deg=mbt, evo_deg=ep.evo_hot_deg, cat_heat=0.0, lambda_act=1.0,
                alternator_a=ep.base_electrical_load_a, battery_v=ep.system_voltage_v,
                map_kpa=25.0 + 175.0 * min(load, 1.0), wheel_w=0.0, service_brake_w=0.0, road_w=0.0,
                **{f"stage_{name}": (hot_w if name == "hot_map" else fuel_w) for name in TRUTH_STAGES},
            )
        columns = {k: np.asarray(v, dtype=np.float64) for k, v in self.rows.items()}
        segments = [{"name": DYNO_CYCLE, "start_s": 0.0, "end_s": DYNO_DURATION_S, "driven": True, "key_on": True,
                     "schedule_distance_km": 0.0}]
        from daq.sim.truth import build_truth
        truth = build_truth(self.config, columns, segments, self.rng)
        truth["dyno"] = {"rpm": DYNO_RPM, "torque_nm": DYNO_TORQUE_NM, "ua_w_per_k": ep.ua_w_per_k,
                         "fmep_hot_bar": eng.fmep_hot_bar(DYNO_RPM),
                         "wall_reference_degc": ep.wall_reference_degc}
        return SimulatedRun(self.config, columns, segments, truth)

    def _soak(self, segment: Segment, t0: float) -> None:
        steps = int(round(segment.duration_s / DT_S))
        for k in range(steps):
            flows = self.thermal.step(self.state, DT_S, self.config.ambient_degc, 0.0, 0.0, 0.0, 0.0, False)
            self._off_row(t0 + k * DT_S, flows.rejected_w)

    def _off_row(self, t: float, rejected_w: float) -> None:
        s = self.state
        self.coolant_sensor_degc += (s.coolant_degc - self.coolant_sensor_degc) * DT_S / \
            self.config.model.thermal.coolant_sensor_tau_s
        zeros = dict.fromkeys(
            ("speed_mps", "distance_m", "gear", "tcc_state", "engine_rpm", "turbine_rpm", "torque_nm", "pedal",
             "brake", "idle", "fuel_cut", "fuel_g_s", "fuel_energy_w", "brake_power_w", "friction_w",
             "alternator_extra_w", "wall_heat_w", "exhaust_w", "tc_loss_w", "gear_loss_w", "ign_act_deg",
             "ign_mbt_deg", "evo_deg", "cat_heat", "alternator_a", "map_kpa", "target_speed_mps", "wheel_w",
             "service_brake_w", "road_w",
             "t_since_key_on_s") + tuple(f"stage_{name}" for name in TRUTH_STAGES), 0.0)
        zeros.update(lambda_act=1.0, battery_v=12.4, map_kpa=98.0, tcc_state=0.0,
                     evo_deg=self.config.model.engine.evo_hot_deg)
        self._record(time_s=t, engine_on=0.0, segment=float(self._segment_index), metal_degc=s.metal_degc,
                     coolant_degc=s.coolant_degc, coolant_sensor_degc=self.coolant_sensor_degc,
                     oil_degc=s.oil_degc, trans_oil_degc=s.trans_oil_degc, rejected_w=rejected_w, **zeros)

    def _drive(self, segment: Segment, t0: float) -> None:
        cfg, eng, dt = self.config, self.engine, self.drivetrain
        ep, vp, dp = eng.p, self.vehicle, self.driver
        noise = _OrnsteinUhlenbeck(self.rng, dp.speed_noise_mps, dp.noise_correlation_s)
        if segment.key_on:
            self.key_on_coolant = self.state.coolant_degc
            self.key_on_time = t0
            cold_start = self.state.coolant_degc < ep.cat_heat_max_coolant_degc
            self.cat_duration_s = eng.cat_heating_duration_s(cfg.ambient_degc) if cold_start else 0.0
            self.v = 0.0
            self.distance = 0.0
            self.integral = 0.0
        m_eff = vp.test_mass_kg * vp.rotating_mass_factor
        steps = int(round(segment.duration_s / DT_S))
        trace_t, trace_v = segment.time_s, segment.speed_mps
        for k in range(steps):
            t_seg = k * DT_S
            t_key = t0 + t_seg - self.key_on_time
            v_sched = float(np.interp(t_seg + DT_S, trace_t, trace_v))
            v_ahead = float(np.interp(t_seg + dp.lookahead_s, trace_t, trace_v))
            wander = noise.step(DT_S) if v_sched > 0.5 else 0.0
            v_target = max(v_sched + wander, 0.0)
            s = self.state
            ctx = EffectContext(t_key, s.coolant_degc, s.oil_degc, s.trans_oil_degc, self.key_on_coolant,
                                cfg.ambient_degc)
            idle_rpm = ep.idle_rpm + sum(e.idle_raise_rpm(ctx) for e in self.effects)
            lam = min(e.lambda_target(ctx) for e in self.effects) if self.effects else 1.0
            alt_extra_a = sum(e.extra_alternator_current_a(ctx) for e in self.effects)
            hidden_w = sum(e.hidden_crank_load_w(ctx) for e in self.effects)
            inhibit = any(e.lockup_inhibited(ctx) for e in self.effects)

            # Driver: feed-forward on the trace's acceleration, PI on the speed error.
            v = self.v
            error = v_target - v
            a_ff = (v_ahead - v_sched) / max(dp.lookahead_s - DT_S, DT_S)
            self.integral = min(max(self.integral + error * DT_S, -2.0), 2.0)
            f_request = m_eff * a_ff + self._road_load_n(max(v, v_target)) + dp.kp_n_per_mps * error \
                + dp.ki_n_per_m * self.integral
            stopped = v_sched <= 0.01 and v < 0.3
            if stopped:
                f_request = min(f_request, 0.0)
                self.integral = 0.0

            speed_kmh = v * KMH_PER_MPS
            pedal_guess = min(max(f_request / 3500.0, 0.0), 1.0)
            gear = dt.select_gear(speed_kmh, pedal_guess)
            n_t = dt.turbine_rpm(v)
            locked = dt.lockup_allowed(speed_kmh, inhibit)
            friction_nm_at = lambda rpm: eng.friction_nm(rpm, s.oil_degc, s.metal_degc)  # noqa: E731

            fuel_cut = False
            tau_t_needed = dt.turbine_torque_nm(f_request)
            if locked:
                n_e = max(n_t + vp.tcc_locked_slip_rpm, idle_rpm)
                n_e = min(n_e, ep.max_rpm)
                tau_e = tau_t = tau_t_needed
            else:
                if tau_t_needed > 0.0:
                    n_e = dt.solve_open_converter(n_t, tau_t_needed)
                else:
                    n_e = 0.0
                if n_e < idle_rpm:
                    n_e = idle_rpm
                tau_e, tau_t = dt.pump_torque_nm(n_e, n_t) if n_e > n_t else (0.0, 0.0)
                if n_e <= n_t:  # coasting with an open converter: the engine idles, nearly unloaded
                    n_e = max(n_t, idle_rpm)
                    tau_e = tau_t = 0.0
            omega = rad_per_s(n_e)
            tau_alt = ep.system_voltage_v * alt_extra_a / ep.alternator_efficiency / omega
            tau_hidden = hidden_w / omega  # a crank load no recorded signal shows (effects.ExhaustHeater)
            tau_f = friction_nm_at(n_e)
            full = eng.full_load_nm(n_e)
            if tau_e > full:
                tau_e = full
                tau_t = full if locked else dt.pump_torque_nm(n_e, n_t)[1] * full / max(tau_e, 1e-9)
            drag = -(tau_f + tau_alt + tau_hidden)
            if locked and tau_e < drag * 0.6 and n_e > ep.fuel_cut_min_rpm:
                fuel_cut = True
                tau_e = tau_t = drag
            elif tau_e < drag * 0.6:
                tau_e = tau_t = max(tau_e, drag * 0.6)  # the driver lifts off; brakes do the rest

            f_engine = dt.wheel_force_n(tau_t) if (locked or tau_t != 0.0) else 0.0
            f_brake = max(f_engine - f_request, 0.0) if (f_request < f_engine) else 0.0
            f_road = self._road_load_n(v)
            f_net = f_engine - f_brake - f_road
            v_new = v + f_net / m_eff * DT_S
            if v_new < 0.0 or (stopped and v_new < v):
                # Brakes hold the car at (or bring it to) rest: only the force needed is used.
                v_new = 0.0 if stopped or v_new < 0.0 else v_new
                f_brake = max(f_engine - f_road - (v_new - v) * m_eff / DT_S, 0.0)
            v_mid = 0.5 * (v + v_new)
            self.v = v_new
            self.distance += v_mid * DT_S

            # Catalyst heating: spark retarded from MBT, exhaust valve opened early.
            w_cat = eng.cat_heating_weight(t_key, self.cat_duration_s)
            mbt = eng.mbt_advance_deg(n_e, tau_e)
            retard = ep.cat_heat_retard_deg * w_cat
            evo_advance = ep.cat_heat_evo_advance_deg * w_cat
            # cold_mbt_shift: the true MBT is earlier than the ECU's (hot) IgnAngleMbt, so the loss is larger.
            eta_s, eta_evo = eng.eta_spark(retard + eng.mbt_cold_shift_deg(s.coolant_degc)), eng.evo_kept(evo_advance)

            # Fuel, stage by stage (module docstring of engine.py).
            stages = dict.fromkeys(TRUTH_STAGES, 0.0)
            brake_w = tau_e * omega
            friction_w = tau_f * omega
            alt_w = tau_alt * omega
            wall_w = exhaust_w = fuel_w = 0.0
            if not fuel_cut:
                def burned_w(tau_friction: float, tau_extra: float) -> float:
                    tau_ind = tau_e + tau_friction + tau_extra
                    return tau_ind * omega / eng.eta_indicated(n_e, tau_ind)

                hot_w = burned_w(eng.hot_friction_nm(n_e), 0.0)
                lub_w = burned_w(tau_f, 0.0)
                stages["hot_map"] = hot_w
                stages["lubricant"] = lub_w
                stages["catalyst_ignition"] = lub_w / eta_s
                stages["catalyst_evvt"] = lub_w / (eta_s * eta_evo)
                base_w = burned_w(tau_f, tau_alt)
                wall_ref_w = ep.wall_heat_fraction * base_w / (eta_s * eta_evo)
                wall_extra_w = max(ep.ua_w_per_k * (ep.wall_reference_degc - s.metal_degc), -0.8 * wall_ref_w)
                stages["engine_hardware"] = stages["catalyst_evvt"] + wall_extra_w
                stages["alternator_recharge"] = base_w / (eta_s * eta_evo) + wall_extra_w
                stages["exhaust_heater"] = burned_w(tau_f, tau_alt + tau_hidden) / (eta_s * eta_evo) + wall_extra_w
                burned = stages["exhaust_heater"]
                fuel_w = burned / lam
                stages["cold_enrichment"] = fuel_w
                wall_w = wall_ref_w + wall_extra_w
                exhaust_w = fuel_w - (brake_w + friction_w + alt_w) - wall_w
            tc_loss_w = max(tau_e * omega - tau_t * rad_per_s(n_t), 0.0) if not locked else \
                tau_e * rad_per_s(vp.tcc_locked_slip_rpm) if tau_e > 0 else 0.0
            gear_loss_w = abs(tau_t * rad_per_s(n_t)) * (1.0 - vp.gear_efficiency)
            trans_heat_w = tc_loss_w + gear_loss_w
            flows = self.thermal.step(s, DT_S, cfg.ambient_degc, v_mid, wall_w, friction_w, trans_heat_w, True)
            self.coolant_sensor_degc += (s.coolant_degc - self.coolant_sensor_degc) * DT_S / \
                self.config.model.thermal.coolant_sensor_tau_s

            at_idle = n_e <= idle_rpm + 1.0 and not locked and f_request <= f_engine + 1.0
            tcc_state = 2.0 if locked else (1.0 if n_t > 0.7 * n_e else 0.0)
            load = (tau_e + tau_f) / max(full + tau_f, 1.0)
            self._record(
                time_s=t0 + t_seg, engine_on=1.0, segment=float(self._segment_index), t_since_key_on_s=t_key,
                target_speed_mps=v_sched, speed_mps=v_mid, distance_m=self.distance, gear=float(gear),
                tcc_state=tcc_state, engine_rpm=n_e, turbine_rpm=n_t, torque_nm=tau_e,
                pedal=0.0 if (fuel_cut or at_idle) else min(max(load, 0.0), 1.0),
                brake=1.0 if f_brake > 1.0 else 0.0, idle=1.0 if at_idle else 0.0, fuel_cut=1.0 if fuel_cut else 0.0,
                fuel_g_s=fuel_w / LHV_E22_J_PER_KG * 1e3, fuel_energy_w=fuel_w, brake_power_w=brake_w,
                friction_w=friction_w, alternator_extra_w=alt_w, wall_heat_w=wall_w, exhaust_w=exhaust_w,
                tc_loss_w=tc_loss_w, gear_loss_w=gear_loss_w, rejected_w=flows.rejected_w,
                wheel_w=f_engine * v_mid, service_brake_w=f_brake * v_mid, road_w=f_road * v_mid,
                metal_degc=s.metal_degc, coolant_degc=s.coolant_degc, coolant_sensor_degc=self.coolant_sensor_degc,
                oil_degc=s.oil_degc, trans_oil_degc=s.trans_oil_degc,
                ign_mbt_deg=mbt, ign_act_deg=mbt - retard, evo_deg=ep.evo_hot_deg - evo_advance,
                cat_heat=1.0 if w_cat > 0.0 else 0.0, lambda_act=lam,
                alternator_a=ep.base_electrical_load_a + alt_extra_a, battery_v=ep.system_voltage_v,
                map_kpa=25.0 + 175.0 * min(max(load, 0.0), 1.0),
                **{f"stage_{name}": value for name, value in stages.items()},
            )


def simulate(config: SimConfig | None = None) -> SimulatedRun:
    return Simulator(config or SimConfig()).run()
