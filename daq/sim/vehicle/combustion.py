"""What the engine burns in one step: catalyst heating (spark retarded from MBT, exhaust valve opened
early) and the fuel, stage by stage, each effect added in the truth's order (``TRUTH_STAGES``)."""

from __future__ import annotations

from dataclasses import dataclass

from daq.sim.run import TRUTH_STAGES
from daq.sim.vehicle.engine import Engine
from daq.sim.vehicle.powertrain import OperatingPoint


@dataclass(slots=True)
class Ignition:
    """Spark and exhaust valve in one step, and the efficiency each keeps."""

    heating_weight: float  # 1 while catalyst heating runs, ramping to 0
    mbt_deg: float         # the ECU's (hot) MBT table
    retard_deg: float
    evo_advance_deg: float
    eta_spark: float
    eta_evo: float


@dataclass(slots=True)
class Fuel:
    """One step's fuel and where its energy goes, in W; ``stages`` is the truth's per-stage fuel."""

    stages: dict[str, float]
    fuel_w: float
    brake_w: float
    friction_w: float
    alternator_w: float
    wall_w: float
    exhaust_w: float


def ignition(engine: Engine, op: OperatingPoint, t_since_key_on_s: float, heating_s: float,
             coolant_degc: float) -> Ignition:
    ep = engine.p
    weight = engine.cat_heating_weight(t_since_key_on_s, heating_s)
    retard = ep.cat_heat_retard_deg * weight
    evo_advance = ep.cat_heat_evo_advance_deg * weight
    # cold_mbt_shift: the true MBT is earlier than the ECU's (hot) IgnAngleMbt, so the loss is larger.
    return Ignition(weight, engine.mbt_advance_deg(op.engine_rpm, op.engine_nm), retard, evo_advance,
                    engine.eta_spark(retard + engine.mbt_cold_shift_deg(coolant_degc)), engine.evo_kept(evo_advance))


def fuel(engine: Engine, op: OperatingPoint, ign: Ignition, lambda_target: float, metal_degc: float,
         post_injection: float = 0.0) -> Fuel:
    """Fuel stage by stage (module docstring of vehicle/engine.py); nothing burns in fuel cut. ``post_injection``
    is a share of the main fuel injected late, burned in the exhaust: fuel without torque (effects.PostInjection)."""
    omega = op.omega
    stages = dict.fromkeys(TRUTH_STAGES, 0.0)
    brake_w, friction_w, alt_w = op.engine_nm * omega, op.friction_nm * omega, op.alternator_nm * omega
    if op.fuel_cut:
        return Fuel(stages, 0.0, brake_w, friction_w, alt_w, 0.0, 0.0)
    n, tau_e, tau_f, kept = op.engine_rpm, op.engine_nm, op.friction_nm, ign.eta_spark * ign.eta_evo
    lub_w = engine.burned_w(n, tau_e, tau_f)
    stages["hot_map"] = engine.burned_w(n, tau_e, engine.hot_friction_nm(n))
    stages["lubricant"] = lub_w
    stages["catalyst_ignition"] = lub_w / ign.eta_spark
    stages["catalyst_evvt"] = lub_w / kept
    base_w = engine.burned_w(n, tau_e, tau_f, op.alternator_nm)
    wall_ref_w = engine.p.wall_heat_fraction * base_w / kept
    wall_extra_w = engine.wall_extra_w(metal_degc, wall_ref_w)
    stages["engine_hardware"] = stages["catalyst_evvt"] + wall_extra_w
    stages["alternator_recharge"] = base_w / kept + wall_extra_w
    loads_nm = op.alternator_nm + op.drag_nm
    stages["gearbox_oil_drag"] = engine.burned_w(n, tau_e, tau_f, loads_nm) / kept + wall_extra_w
    stages["exhaust_heater"] = engine.burned_w(n, tau_e, tau_f, loads_nm + op.hidden_nm) / kept + wall_extra_w
    stages["post_injection"] = stages["exhaust_heater"] * (1.0 + post_injection)
    fuel_w = stages["post_injection"] / lambda_target
    stages["cold_enrichment"] = fuel_w
    wall_w = wall_ref_w + wall_extra_w
    return Fuel(stages, fuel_w, brake_w, friction_w, alt_w, wall_w, fuel_w - (brake_w + friction_w + alt_w) - wall_w)
