"""An interval for every share: what the bags, the fitted i and the modelling choices leave open.

A share is one number only if every input and every modelling choice were certain.
Each interval here is the central part of the shares' weighted distribution (results/weighted.py: the
readings weighted by their fit to the measured curve, the noise and the lacks in quadrature) under:

- the viscosity exponent i at +- 1.96 sigma (engine file ``viscosity_exponent_sigma``),
  clipped to the documented range I_RANGE;
- the other friction temperature (sump or film estimate), the other EVO loss form and
  every other wall temperature of eq. 10 the run allows (coolant, head thermocouple,
  the wall node's estimate);
- the fuel map's resolution: the shares on the map with every other torque point (the
  even and the odd ones), an upper estimate of the full map's interpolation error (it is
  largest near the zero-fuel kink at negative torque, where coasting runs);
- the order of evaluation: every effect on the hot phase's operating points (the
  paper's) or on the cold phase's (where the cold engine really ran); effects and
  operating points interact, and neither order is the right one;
- the bags' noise (BAG_NOISE_PCT per bag, 1 sigma, at 1.96 sigma): map-based shares
  are scaled to the hot bag and divided by it, so it cancels; eq. 10 is not scaled, so
  the hardware share moves with 1/hot bag; and the hardware term closed on the bags
  (closure.py, bounded) is a second estimate of it, with the bags' noise on the
  increase;
- the 100 ms rows under the operating points: that row is the difference of two whole
  phases' map fuel, and the map of a row's mean signal is not the row's mean of the map
  in transients. Each phase's map fuel is evaluated again with every row moved half a
  row later (the mean of two neighbours, the other half of the bins); the change per
  phase is its sampling error, and the two are combined in quadrature because the
  phases' errors need not cancel (sampling_halfwidth_g; on the simulated vehicle the
  change is 0.2-0.35 g per phase, its true errors 0.25-0.37 g);
- where the engine file lacks a quantity, its class default's spread (engine_defaults.py);
- the recorded signals' resolution and the 100 ms rows: at least RESOLUTION_FRACTION of
  the share either side (on the simulated vehicle, shares from the 10 Hz rows differ from
  the simulator's continuous truth by up to ~1 % for effects read straight off spark,
  EVO and temperatures), and never less than FLOOR_PT, the two decimals Table 1 prints.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from postproc.engine_file import EngineData, FuelMap
from postproc.models.cold_phase import EFFECTS, ModelInputs, PhaseInputs, run_model, wall_temperatures
from postproc.models.hot_map import hot_fuel_g_s
from postproc.models.options import ModelOptions
from postproc.results import structural, weighted

Z95 = 1.96
BAG_NOISE_PCT = 0.3
I_RANGE = (0.10, 0.50)  # the paper quotes 0.19-0.30 for SI engines; beyond this range a fit is not believed
RESOLUTION_FRACTION = 0.02
FLOOR_PT = 0.02
KEYS = (*EFFECTS, "operating_points")


def _cumulative_g(model, dt_s: float) -> dict[str, np.ndarray]:
    """Each share's fuel from the start of the phase to the end of each row, g."""
    flows = {e: model.effect_g_s[e] for e in EFFECTS} | {"operating_points": model.operating_points_g_s}
    return {k: np.cumsum(v) * dt_s for k, v in flows.items()}


def _other_choices(inputs: ModelInputs, options: ModelOptions) -> list[tuple[str, ModelOptions]]:
    """``field=value`` and the options with each modelling choice not taken, one at a time: the other
    friction temperature, the other EVO loss, every other wall temperature the phases allow."""
    friction = "film" if options.friction_temperature == "sump" else "sump"
    evo_loss = "polytropic" if options.evo_loss == "linear" else "linear"
    others = [(f"friction_temperature={friction}", replace(options, friction_temperature=friction)),
              (f"evo_loss={evo_loss}", replace(options, evo_loss=evo_loss))]
    return others + [(f"wall_temperature={w}", replace(options, wall_temperature=w))
                     for w in wall_temperatures(inputs.cold, inputs.hot) if w != options.wall_temperature]


def scenario_curves(inputs: ModelInputs, engine: EngineData, options: ModelOptions, i_sigma: float,
                    maps: dict[str, FuelMap] | None = None) -> dict[str, dict[str, np.ndarray]]:
    """Scenario name -> every share's cumulative fuel per row (g), so that an interval can be had at
    any distance (shares_at); ``options`` carry the i the chosen model ran with; ``maps``: other hot
    maps the data allow (a map fitted on the run: its slopes at +- 1.96 sigma)."""
    dt_s, base = inputs.dt_s, options
    fmap = engine.fuel.fuel_map
    assert base.viscosity_exponent is not None and fmap is not None, "the chosen model's i and a hot map"
    chosen = run_model(inputs, engine, base)
    out = {"chosen": _cumulative_g(chosen, dt_s)}
    for sign in (-1, +1):
        i = float(np.clip(base.viscosity_exponent + sign * Z95 * i_sigma, *I_RANGE))
        out[f"i={i:.3f}"] = _cumulative_g(run_model(inputs, engine, replace(base, viscosity_exponent=i)), dt_s)
    for name, other in _other_choices(inputs, base):
        out[name] = _cumulative_g(run_model(inputs, engine, other), dt_s)
    halves = (("map, even torque points", slice(None, None, 2)), ("map, odd torque points", slice(1, None, 2)))
    for name, cols in halves:
        coarse_map = FuelMap(fmap.speed_rpm, fmap.torque_nm[cols], fmap.fuel_g_per_s[:, cols])
        coarse = engine.changed(("fuel.fuel_map", coarse_map))
        out[name] = _cumulative_g(run_model(inputs, coarse, base), dt_s)
    for name, other_map in (maps or {}).items():
        out[name] = _cumulative_g(run_model(inputs, engine.changed(("fuel.fuel_map", other_map)), base), dt_s)
    for name, fields in engine.provenance.assumed:  # the spread of a class default the engine file fell back to
        out[name] = _cumulative_g(run_model(inputs, engine.changed(*fields), base), dt_s)
    for name, m in structural.scenarios(inputs, engine, base).items():
        out[name] = _cumulative_g(m, dt_s)  # what the lab's data leave open (results/structural.py)
    # Every effect on the cold phase's operating points, the hot map on the same bag scale.
    cold, hot = inputs.cold, inputs.hot
    moved = replace(hot, speed_rpm=cold.speed_rpm, torque_nm=cold.torque_nm, fuelled_fraction=cold.fuelled_fraction)
    raw_g = float(hot_fuel_g_s(fmap, moved.speed_rpm, moved.torque_nm, moved.fuelled_fraction).sum() * dt_s)
    m = run_model(replace(inputs, hot=moved, hot_bag_g=chosen.hot_scale * raw_g), engine, base)
    at_cold = _cumulative_g(m, dt_s)
    at_cold["operating_points"] = out["chosen"]["operating_points"] + sum(
        out["chosen"][e] - at_cold[e] for e in EFFECTS)  # what is left of the same total for the operating points
    out["effects at the cold points"] = at_cold
    return out


def shares_at(curves: dict[str, dict[str, np.ndarray]], row: int, hot_g: float) -> dict[str, dict[str, float]]:
    """Scenario name -> shares (% of ``hot_g``, the hot fuel over the same stretch) up to the end of ``row``."""
    return {name: {k: float(v[row] / hot_g * 100.0) for k, v in shares.items()} for name, shares in curves.items()}


def _half_row_later(values: np.ndarray) -> np.ndarray:
    moved = values.astype(np.float64, copy=True)
    moved[:-1] = 0.5 * (values[:-1] + values[1:])
    return moved


def sampling_halfwidth_g(cold: PhaseInputs, hot: PhaseInputs, fuel_map: FuelMap, hot_scale: float,
                         dt_s: float) -> np.ndarray:
    """Half-width (g, from the start of the phase to the end of each row) the 100 ms rows leave on
    the operating points (module docstring)."""
    changes_g = []
    for phase in (cold, hot):
        rows = hot_fuel_g_s(fuel_map, phase.speed_rpm, phase.torque_nm, phase.fuelled_fraction)
        moved = hot_fuel_g_s(fuel_map, _half_row_later(phase.speed_rpm), _half_row_later(phase.torque_nm),
                             phase.fuelled_fraction)
        changes_g.append(np.cumsum(np.nan_to_num(moved - rows)) * dt_s * hot_scale)
    return np.hypot(*changes_g)


RESOLUTION, BAGS = "resolution", "bags"  # share_intervals' own terms besides weighted.terms: the floor, the bags


def share_intervals(scenarios: dict[str, dict[str, float]], weights: weighted.Weights | None = None,
                    halfwidths_pt: dict[str, float] | None = None, *, level: float = 0.95,
                    leave_out: str | None = None, closing: tuple[float, float] | None = None
                    ) -> dict[str, tuple[float, float]]:
    """[lo, hi] per share at ``level``, % of the hot bag, from the scenarios weighted (results/weighted.py;
    ``weights``: the readings' and the measured inputs', alike without); ``halfwidths_pt``: a share's least
    half-width at 95 % from an error no scenario shows (the operating points' row sampling); ``leave_out``: a
    term left out (weighted.terms, RESOLUTION or BAGS), to measure its cost."""
    out = {}
    for key in KEYS:
        values = {name: s[key] for name, s in scenarios.items()}
        chosen = values["chosen"]
        floor = 0.0 if leave_out == RESOLUTION else \
            max(RESOLUTION_FRACTION * abs(chosen), FLOOR_PT, (halfwidths_pt or {}).get(key, 0.0))
        lo, hi = weighted.interval(values, weights or weighted.Weights(), floor_pt=floor, level=level,
                                   leave_out=leave_out)
        bags = key == "engine_hardware" and leave_out != BAGS
        if bags:  # eq. 10 is not scaled to the hot bag: every reading moves with 1/hot bag
            relative = weighted.STANDARD_NORMAL.inv_cdf(0.5 * (1.0 + level)) * BAG_NOISE_PCT / 100.0
            lo, hi = lo * (1.0 - relative), hi * (1.0 + relative)
        if key in EFFECTS:  # a paper effect costs fuel: below zero only where a scenario itself is
            lo = max(lo, min(0.0, min(values.values())))
        if bags and closing is not None:  # the bags' own estimate, with their noise
            closing_pct, measured_pct = closing
            z = weighted.STANDARD_NORMAL.inv_cdf(0.5 * (1.0 + level))
            sigma = BAG_NOISE_PCT * np.sqrt(2.0) * (1.0 + measured_pct / 100.0)
            lo, hi = min(lo, max(closing_pct - z * sigma, 0.0)), max(hi, closing_pct + z * sigma)
        out[key] = (float(lo), float(hi))
    return out
