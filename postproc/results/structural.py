"""Scenarios for what the lab's data cannot pin down, and the joint figure of effects they trade.

The intervals of postproc/results/intervals.py move one input at a time around one fitted engine. An
engine whose structure differs from the model's needs the alternatives its data leave open,
each one consistent with the same data:

- the dyno warm-up's readings (postproc/fits/dyno_ridge.py): friction on an oil film leaning on
  the coolant by w with its own i and UA. i and UA come from one warm-up together, so they
  move together; the one-at-a-time +-1.96 sigma on i with UA held is not this;
- UA at the cycle's load: the chosen model moves eq. 10's UA from the dyno's one operating point
  to the cycle's heat flow (models/hardware.py, Woschni's exponent 0.8); as fitted, and in proportion
  to the fuel flow (exponent 1), are the readings on either side;
- what the ECU's torque holds: EMS_EngTorqueAct is the ECU's own torque model, not a torque
  meter, and the chosen operating-points row takes the cold torque less the share phi of the
  lubricant's extra torque it shows (models/torque_friction.py). phi is measured only where the
  phases share a locked operating point; that it holds at idle and with the converter open is an
  assumption, so the row is also taken with none (a torque meter) and with all of it;
- the expansion: where the engine file gives no compression ratio and polytropic exponent, the
  polytropic EVO loss at the corners of a spark-ignition engine's range (EXPANSION_CORNERS);
- the warm-up's readings: where the engine file has i but no ``[[friction.dyno_alternatives]]`` and eq. 10's
  walls are the coolant, the i of a warm-up fitted on the coolant is one reading of a ridge it cannot resolve
  (fits/dyno_ridge.py), so the class's band of i (engine_defaults.py) is left open (a wall node or a head
  thermocouple resolves it);
- UA's operating point: where the engine file does not give the dyno's fuel flow at which UA was fitted
  (``ua_fuel_g_per_s``), the cycle's heat-flow move of UA is taken from a dyno point at the hot phase's
  light and heavy running (UA_POINT_QUANTILES of its fuel flow), a lack the report names;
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

from postproc import engine_defaults as defaults
from postproc.engine_file import EngineData
from postproc.models import hardware
from postproc.models.cold_phase import ModelInputs, ModelResult, run_model
from postproc.models.hot_map import hot_fuel_g_s
from postproc.models.options import ModelOptions
from postproc.results import weighted

MBT_SHIFT_PRIOR_DEG_PER_K = 0.1  # cold MBT earlier by a few degrees at 20-40 degC coolant (literature range)
EXPANSION_CORNERS = ((9.0, 1.25), (13.0, 1.38))  # compression ratio and polytropic exponent of SI engines
PAIRS = (("lubricant", "engine_hardware"),)
Z95 = 1.96
UA_POINT_QUANTILES = (0.1, 0.9)  # a dyno warm-up's steady point: anywhere between the cycle's light and heavy running


def scenarios(inputs: ModelInputs, engine: EngineData, options: ModelOptions) -> dict[str, ModelResult]:
    """Scenario name -> ModelResult for every alternative the engine file records as left open."""
    out: dict[str, ModelResult] = {}
    ua0 = engine.heat.ua_w_per_k if options.ua_w_per_k is None else options.ua_w_per_k
    readings = [("chosen", engine, replace(options, ua_w_per_k=ua0))]
    for w, i, ua in engine.friction.dyno_alternatives:
        e = engine.changed(("friction.film_coolant_weight", w), ("friction.film_shear_k_per_krpm", 0.0))
        readings.append((f"dyno film w={w:g}", e, replace(
            options, viscosity_exponent=i, ua_w_per_k=ua if options.ua_w_per_k is None else options.ua_w_per_k,
            friction_temperature="film")))
    moved = hardware.moves_ua(engine, options)
    for name, e, o in readings:
        if name != "chosen":
            out[name] = run_model(inputs, e, o)
        if moved:  # eq. 10's UA as fitted at the dyno's one operating point, and with the heat in proportion to fuel
            out[f"{name}, UA as fitted at the dyno's fuel flow"] = run_model(inputs, e, replace(o, ua_heat_flow="dyno"))
            out[f"{name}, UA in proportion to the fuel flow"] = run_model(inputs, e, replace(o, ua_heat_flow="fuel"))
    chosen = run_model(inputs, engine, options)
    for share, label in ((0.0, "none"), (1.0, "all")):  # phi is measured at shared operating points only
        if share != chosen.torque_friction.share:
            out[f"EMS_EngTorqueAct holds {label} of the cold friction"] = run_model(
                inputs, engine, replace(options, torque_friction_share=share))
    if not engine.provenance.expansion_measured:  # the polytropic EVO loss on the SI engine's range of r and k
        for r, k in EXPANSION_CORNERS:
            e = engine.changed(("valves.compression_ratio", r), ("valves.expansion_polytropic", k))
            out[f"polytropic EVO, r={r:g}, k={k:g}"] = run_model(inputs, e, replace(options, evo_loss="polytropic"))
    out |= _unknown_ua_point(inputs, engine, options)
    if not engine.friction.dyno_alternatives and defaults.I_SENTENCE not in engine.provenance.fallbacks \
            and options.wall_temperature == "coolant":
        for i in (defaults.VISCOSITY_EXPONENT - Z95 * defaults.VISCOSITY_EXPONENT_SIGMA,
                  defaults.VISCOSITY_EXPONENT + Z95 * defaults.VISCOSITY_EXPONENT_SIGMA):
            out[f"class i={i:.3f} (no dyno readings)"] = run_model(inputs, engine,
                                                                   replace(options, viscosity_exponent=i))
    if not engine.provenance.mbt_cold_shift_measured:
        e = engine.changed(("spark.mbt_cold_shift_deg_per_k", MBT_SHIFT_PRIOR_DEG_PER_K))
        out[f"cold MBT {MBT_SHIFT_PRIOR_DEG_PER_K:g} deg/K earlier"] = run_model(inputs, e, options)
    return out


def _unknown_ua_point(inputs: ModelInputs, engine: EngineData, options: ModelOptions) -> dict[str, ModelResult]:
    """Where the file does not say at which fuel flow UA was measured: UA moved to the cycle's heat flow from a
    dyno point anywhere in the hot phase's own running (its fuel flow's UA_POINT_QUANTILES)."""
    if engine.heat.ua_fuel_g_per_s or options.ua_heat_flow == "dyno" or options.wall_temperature != "coolant" \
            or engine.fuel.fuel_map is None:
        return {}
    hot = inputs.hot
    fuel = hot_fuel_g_s(engine.fuel.fuel_map, hot.speed_rpm, hot.torque_nm, hot.fuelled_fraction)
    fuel = fuel[np.isfinite(fuel) & (fuel > 0)]
    if fuel.size == 0:
        return {}
    return {f"UA fitted at {f:.3g} g/s (its operating point unknown)": run_model(
        inputs, engine.changed(("heat.ua_fuel_g_per_s", float(f))), options)
        for f in np.quantile(fuel, UA_POINT_QUANTILES)}


def joint(scenario_shares: dict[str, dict[str, float]], weights: weighted.Weights | None = None,
          intervals_pct: dict[str, tuple[float, float]] | None = None, floor_pt: float = 0.02) -> dict[str, dict]:
    """Per pair of effects whose scenarios trade one against the other: their sum, its interval (weighted as
    each share's, results/weighted.py), and whether the data separate them (the sum's interval narrower than
    the wider of the two apart, ``intervals_pct``: not separable)."""
    out = {}
    chosen = scenario_shares["chosen"]
    for a, b in PAIRS:
        sums = {name: s[a] + s[b] for name, s in scenario_shares.items()}
        lo, hi = weighted.interval(sums, weights or weighted.Weights(), floor_pt=floor_pt)
        apart = max(intervals_pct[k][1] - intervals_pct[k][0] for k in (a, b)) if intervals_pct else 0.0
        separable = hi - lo >= apart
        out[f"{a}+{b}"] = {"share": round(chosen[a] + chosen[b], 4), "interval": [round(lo, 4), round(hi, 4)],
                           "separable": bool(separable),
                           "note": "separable: each share's own interval holds" if separable else
                           "the data do not separate these two: read their sum"}
    return out


def table_note(joint_pct: dict[str, dict]) -> str:
    """Table 1's word on effects the data cannot separate (empty when they can): their sum and its interval."""
    return "".join(f"; {k.replace('+', ' and ').replace('_', ' ')} are not separable by these data: together "
                   f"+{j['share']:.2f} % [{j['interval'][0]:.2f}, {j['interval'][1]:.2f}]"
                   for k, j in joint_pct.items() if not j["separable"])
