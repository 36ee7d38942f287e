"""Scenarios for what the lab's data cannot pin down, and the joint figure of effects they trade.

The intervals of postproc/results/intervals.py move one input at a time around one fitted engine. An
engine whose structure differs from the model's needs the alternatives its data leave open,
each one consistent with the same data:

- the dyno warm-up's readings (postproc/fits/dyno_ridge.py): friction on an oil film leaning on
  the coolant by w with its own i and UA. i and UA come from one warm-up together, so they
  move together; the one-at-a-time +-1.96 sigma on i with UA held is not this;
- UA at the cycle's load: eq. 10's UA is fitted at the dyno's one operating point, but the
  gas-side heat transfer grows with the charge's flow (Woschni: h ~ (p w)^0.8), so at the
  FTP's lighter loads the same walls take less; scaled by (fuel / dyno fuel)^HEAT_FLOW_EXPONENT,
  the fuel weighted by the cold-hot wall difference that eq. 10 multiplies it with;
- what the ECU's torque holds: EMS_EngTorqueAct is the ECU's own torque model, not a torque
  meter; a cold engine's idle and pedal controllers add air for its extra friction, and part of
  it shows in that torque, so the operating-points row (the hot map at the cold phase's torque)
  counts part of the lubricant's fuel again. Its lower bound takes the cold torque less the
  lubricant model's extra friction (all of it in the ECU's torque); the upper is the row as is;
- the expansion: where the engine file gives no compression ratio and polytropic exponent, the
  polytropic EVO loss at the corners of a spark-ignition engine's range (EXPANSION_CORNERS);
- the cold MBT: where no cold MBT sweep was made (the engine file gives no
  ``mbt_cold_shift_deg_per_k``), the true MBT of a cold chamber may be earlier than the ECU's
  hot table by up to MBT_SHIFT_PRIOR_DEG_PER_K per K of coolant below the warm value.

A share whose scenarios trade it against another one (lubricant against hardware on a
single warm-up) is not separable from the data: ``joint()`` gives their sum with its
interval, which is narrower than the two apart.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from postproc.engine_file import EngineData
from postproc.models import lubricant, operating_points
from postproc.models.cold_phase import ModelInputs, ModelResult, PhaseInputs, run_model
from postproc.models.hot_map import hot_fuel_g_s
from postproc.models.options import ModelOptions

HEAT_FLOW_EXPONENT = 0.8  # Woschni's h ~ (p w)^0.8; the charge's flow follows the fuel
MBT_SHIFT_PRIOR_DEG_PER_K = 0.1  # cold MBT earlier by a few degrees at 20-40 degC coolant (literature range)
EXPANSION_CORNERS = ((9.0, 1.25), (13.0, 1.38))  # compression ratio and polytropic exponent of SI engines
PAIRS = (("lubricant", "engine_hardware"),)


def heat_flow_factor(cold: PhaseInputs, hot: PhaseInputs, engine, ua_fuel_g_per_s: float) -> float:
    """UA's factor from the dyno's fuel flow to the cycle's, weighted by the cold-hot coolant difference."""
    fuel = hot_fuel_g_s(engine.fuel_map, hot.speed_rpm, hot.torque_nm, hot.fuelled_fraction)
    weight = np.clip(np.nan_to_num(hot.coolant_degc - cold.coolant_degc), 0.0, None)
    if weight.sum() <= 0 or ua_fuel_g_per_s <= 0:
        return 1.0
    return float((np.sum(fuel * weight) / weight.sum() / ua_fuel_g_per_s) ** HEAT_FLOW_EXPONENT)


def scenarios(inputs: ModelInputs, engine: EngineData, options: ModelOptions) -> dict[str, ModelResult]:
    """Scenario name -> ModelResult for every alternative the engine file records as left open."""
    cold, hot = inputs.cold, inputs.hot
    out: dict[str, ModelResult] = {}
    ua0 = engine.ua_w_per_k if options.ua_w_per_k is None else options.ua_w_per_k
    readings = [("chosen", engine, replace(options, ua_w_per_k=ua0))]
    for w, i, ua in engine.dyno_alternatives:
        e = replace(engine, film_coolant_weight=w, film_shear_k_per_krpm=0.0)
        readings.append((f"dyno film w={w:g}", e, replace(
            options, viscosity_exponent=i, ua_w_per_k=ua if options.ua_w_per_k is None else options.ua_w_per_k,
            friction_temperature="film")))
    factor = heat_flow_factor(cold, hot, engine, engine.ua_fuel_g_per_s) if engine.ua_fuel_g_per_s else None
    for name, e, o in readings:
        if name != "chosen":
            out[name] = run_model(inputs, e, o)
        if factor is not None and o.wall_temperature == "coolant":
            out[f"{name}, UA at the cycle's heat flow (x{factor:.2f})"] = run_model(
                inputs, e, replace(o, ua_w_per_k=o.ua_w_per_k * factor))
    out["EMS_EngTorqueAct holds the cold friction"] = torque_holds_friction(inputs, engine, options)
    if not engine.expansion_measured:  # the polytropic EVO loss on the SI engine's range of r and k
        for r, k in EXPANSION_CORNERS:
            e = replace(engine, compression_ratio=r, expansion_polytropic=k)
            out[f"polytropic EVO, r={r:g}, k={k:g}"] = run_model(inputs, e, replace(options, evo_loss="polytropic"))
    if not engine.mbt_cold_shift_measured:
        e = replace(engine, mbt_cold_shift_deg_per_k=MBT_SHIFT_PRIOR_DEG_PER_K)
        out[f"cold MBT {MBT_SHIFT_PRIOR_DEG_PER_K:g} deg/K earlier"] = run_model(inputs, e, options)
    return out


SAME_SPEED_FRACTION = 0.02  # rows at the same engine speed in both phases: the same operating point
DRIVING_NM = 0.0  # and pulling in both (idling too): not coasting


def shared_points(cold: PhaseInputs, hot: PhaseInputs) -> np.ndarray:
    """Rows where both phases run at the same speed, fuelled and pulling: the same operating point, where
    a difference of the ECU's torque can only be load or the ECU's own torque model."""
    return (np.abs(cold.speed_rpm - hot.speed_rpm) < SAME_SPEED_FRACTION * hot.speed_rpm) \
        & (cold.torque_nm > DRIVING_NM) & (hot.torque_nm > DRIVING_NM) \
        & (cold.fuelled_fraction > 0.99) & (hot.fuelled_fraction > 0.99)


def friction_in_torque(cold: PhaseInputs, hot: PhaseInputs, dtau_nm: np.ndarray) -> tuple[float, float]:
    """How much of the modelled extra friction the ECU's torque holds where the phases share an operating
    point: the cold-minus-hot torque there regressed on the extra friction, phi and its sigma (20 blocks)."""
    same = shared_points(cold, hot) & np.isfinite(dtau_nm)
    if same.sum() < 100 or not np.any(dtau_nm[same] > 0):
        return 1.0, 0.0  # nothing to tell by: the bound stays at all of it
    x, y = dtau_nm[same], (cold.torque_nm - hot.torque_nm)[same]
    phi = float((x * y).sum() / (x * x).sum())
    blocks = np.array_split(np.arange(x.size), 20)
    jack = [float(np.delete(x * y, b).sum() / np.delete(x * x, b).sum()) for b in blocks]
    sigma = float(np.sqrt((len(jack) - 1) / len(jack) * np.sum((np.array(jack) - np.mean(jack)) ** 2)))
    return phi, sigma


def torque_holds_friction(inputs: ModelInputs, engine: EngineData, options: ModelOptions) -> ModelResult:
    """The chosen model with the operating points taken on the cold torque less the part of the lubricant
    model's extra friction the ECU's torque (its own model, not a torque meter) may show: where the two phases
    share an operating point, phi + 2 sigma of friction_in_torque (0..1); elsewhere all of it. The other
    rows are the chosen ones."""
    cold, hot = inputs.cold, inputs.hot
    chosen = run_model(inputs, engine, options)
    x = engine.viscous_fraction if options.viscous_fraction is None else options.viscous_fraction
    dtau = np.nan_to_num(lubricant.extra_friction_nm(
        engine.fmep_reference_bar(cold.speed_rpm), cold.oil_degc, hot.oil_degc, engine.reference_oil_degc,
        chosen.viscosity_exponent, engine.displacement_m3, engine.vogel_mm2_s_k_degc, x))
    phi, sigma = friction_in_torque(cold, hot, dtau)
    # measured where the phases share an operating point; elsewhere (the cold engine's raised idle, an open
    # converter) nothing tells, and an idle controller makes up all of the friction with air: all of it
    share = np.where(shared_points(cold, hot), float(np.clip(phi + 2.0 * sigma, 0.0, 1.0)), 1.0)
    op = operating_points.operating_points_fuel_g_s(engine.fuel_map, chosen.hot_scale, cold.speed_rpm,
                                                    cold.torque_nm - share * dtau, cold.fuelled_fraction,
                                                    hot.speed_rpm, hot.torque_nm, hot.fuelled_fraction)
    return replace(chosen, operating_points_g_s=op)


def joint(scenario_shares: dict[str, dict[str, float]], floor_pt: float = 0.02) -> dict[str, dict]:
    """Per pair of effects whose scenarios trade one against the other: their sum, its interval, and
    whether the data separate them (the sum's interval narrower than the wider one apart: not separable)."""
    out = {}
    chosen = scenario_shares["chosen"]
    for a, b in PAIRS:
        sums = [s[a] + s[b] for s in scenario_shares.values()]
        width = max(sums) - min(sums)
        apart = max(max(s[k] for s in scenario_shares.values()) - min(s[k] for s in scenario_shares.values())
                    for k in (a, b))
        out[f"{a}+{b}"] = {"share": round(chosen[a] + chosen[b], 4),
                           "interval": [round(min(min(sums), chosen[a] + chosen[b] - floor_pt), 4),
                                        round(max(max(sums), chosen[a] + chosen[b] + floor_pt), 4)],
                           "separable": bool(width >= apart),
                           "note": "the data do not separate these two: read their sum" if width < apart else
                           "separable: each share's own interval holds"}
    return out


def table_note(joint_pct: dict[str, dict]) -> str:
    """Table 1's word on effects the data cannot separate (empty when they can): their sum and its interval."""
    return "".join(f"; {k.replace('+', ' and ').replace('_', ' ')} are not separable by these data: together "
                   f"+{j['share']:.2f} % [{j['interval'][0]:.2f}, {j['interval'][1]:.2f}]"
                   for k, j in joint_pct.items() if not j["separable"])
