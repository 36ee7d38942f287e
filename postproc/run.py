"""``analyse()``: one run (or a cold and a hot file) to an ``Outcome``, computed once, in one direction.

The steps, in the order ``analyse`` calls them: load -> decode -> align (each file, pipeline/prepare.py)
-> phases (the cold test and its hot repeat, pipeline/find.py, each on its own time base and checked)
-> inputs (what the model reads, with the wall estimate the engine file's node gives) -> models (the
paper's with the options given, every choice not taken beside them and the intervals' scenarios) ->
one Analysis (facts) -> what follows from it (results/derive.py) -> the residual loop on its facts ->
the validation against a second run -> one Outcome. The command line and a batch runner both call this, and the
renderers only read what it returns; it prints nothing and reports progress through an optional
callback, so it runs the same under rich or Dask.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coldphase.errors import DataError
from postproc import names
from postproc.choices import EVO_LOSSES, FRICTION_TEMPERATURES
from postproc.config import AnalysisConfig
from postproc.engine_file import EngineData, load_engine
from postproc.models.cold_phase import ModelInputs, ModelResult, run_model, wall_temperatures, with_walls_chosen
from postproc.models.data_map import DataMap, fit_hot_map
from postproc.models.options import ModelOptions
from postproc.models.wall_estimate import G_PER_KG, wall_degc
from postproc.pipeline.align import DT_S
from postproc.pipeline.calibration import calibration_snapshot
from postproc.pipeline.reading import Reading
from postproc.pipeline.diagnostics import data_notes
from postproc.pipeline.find import PHASE_FINDING, find
from postproc.pipeline.inputs import checked, phase_inputs, phase_table
from postproc.pipeline.load import bags_of
from postproc.pipeline.measured import ecu_fuel
from postproc.pipeline.phases import following
from postproc.pipeline.prepare import aligned, decoded_run, read
from postproc.pipeline.stabilised import joined, stabilised
from postproc.pipeline.types import (Bags, Found, LoadedRun, MeasuredFuel, PhaseInputs, Prepared, Progress, Share,
                                     Stabilised, silent)
from postproc.residual.facts import LoopFacts
from postproc.residual.loop import close_loop
from postproc.residual.result import ResidualResult
from postproc.residual.thresholds import LoopOptions
from postproc.results.analysis import Analysis, Derived, Outcome
from postproc.results.derive import derive, loop_facts, outcome
from postproc.results.intervals import sampling_halfwidth_g, scenario_curves
from postproc.results.quality import model_notes
from postproc.schedule import Cycle, cycle_of_sheet
from postproc.validate import validate


@dataclass(frozen=True)
class Phases:
    """The phases found, each on its own time base with its short holes filled (how many rows: ``filled``)."""

    found: Found
    cold: pd.DataFrame
    hot: pd.DataFrame
    filled: tuple[dict[str, int], dict[str, int]]


@dataclass(frozen=True)
class Inputs:
    """What the models read, and the ECU's fuel of each phase they are set against."""

    model: ModelInputs
    cold_ecu: MeasuredFuel | None
    hot_ecu: MeasuredFuel | None
    density_kg_per_l: float


@dataclass(frozen=True)
class Modelled:
    """The models' results: the engine and options as run, and what a choice not taken would have said."""

    engine: EngineData
    options: ModelOptions
    model: ModelResult
    data_map: DataMap | None
    alternatives: dict[str, dict[str, float]]
    scenarios: dict
    sampling_g: np.ndarray  # the bags' sampling half-width along the phase (intervals.sampling_halfwidth_g)


@contextmanager
def _naming_file(path: Path) -> Iterator[None]:
    try:
        yield
    except DataError as error:
        raise DataError(f"{path}: {error}") from None


def analyse(run_path: str | Path, config: AnalysisConfig = AnalysisConfig(),
            progress: Progress | None = None, *, validate_against: Path | None = None,
            derived: Callable[[Analysis, Derived], None] | None = None) -> Outcome:
    """The paper's cold-phase analysis of one recording with its hot repeat (FTP-75: phase 1 against
    phase 3), or of a cold and a separate hot file, as ``config`` asks (postproc/config.py);
    ``validate_against`` the same test recorded with catalyst heating off (postproc/validate.py);
    ``derived`` is given the facts and what follows from them before the residual loop runs (the report's
    figures of them are drawn meanwhile, postproc/figure_worker.py)."""
    report = progress or silent
    cold_path = Path(run_path)
    engine = load_engine(config.engine_path)
    cold_file, hot_file, cycle = _files(cold_path, config, report)
    found = find(cold_file, hot_file, cycle, report)
    if config.engine_path is None:
        _simulated_or_stop(cold_file.loaded)
    bags = bags_of(cold_file.loaded.test, str(cold_path), hot_file.loaded.test if hot_file is not cold_file else None,
                   found.cycle)
    phases = _phases(found)
    report("running the model", 0.9)
    inputs = _inputs(phases, engine, bags)
    modelled = _models(phases, inputs, engine, config.options)
    analysis = _analysis(phases, inputs, modelled, bags)
    return _outcome(analysis, config.loop, validate_against, report, derived)


def _outcome(analysis: Analysis, loop: LoopOptions, validate_against: Path | None, report: Progress,
             early: Callable[[Analysis, Derived], None] | None) -> Outcome:
    """The one Outcome: the facts, what follows from them, the residual loop's result, the validation."""
    derived = derive(analysis)
    if early is not None:
        early(analysis, derived)
    report("closing the loop", 0.95)
    residual = residual_or_error(loop_facts(analysis, derived), loop)
    validation = None
    if validate_against is not None:
        report("validating against the second run", 0.98)
        validation = validate(analysis.bags, derived, validate_against)
    report("done", 1.0)
    return outcome(analysis, derived, residual, validation)


def _files(cold_path: Path, config: AnalysisConfig, report: Progress) -> tuple[Prepared, Prepared, Cycle]:
    """Load -> decode -> align each file (0..80 % of the progress; one file twice for a single run), and the
    cycle driven (the config's, else the one the cold file's test sheet names)."""
    ecu_path = None if config.ecu_path is None else Path(config.ecu_path)
    reading = Reading(config.dbc, config.channel_map)
    if config.hot_path is None:
        cold_file = _prepared(cold_path, Share(report, 0.0, 0.8), ecu_path, reading)
        return cold_file, cold_file, config.cycle or cycle_of_sheet(cold_file.loaded.test, str(cold_path))
    cold_file = _prepared(cold_path, Share(report, 0.0, 0.4), ecu_path, reading)
    cycle = config.cycle or cycle_of_sheet(cold_file.loaded.test, str(cold_path))
    return cold_file, _prepared(Path(config.hot_path), Share(report, 0.4, 0.4), None, reading), cycle


def _prepared(path: Path, part: Share, ecu_path: Path | None, reading: Reading) -> Prepared:
    """One file through the first three steps, on a whole-run table of what phase finding reads."""
    loaded = read(path, part, reading.dbc)
    decoded, clock = decoded_run(loaded, part, ecu_path, reading)
    return aligned(loaded, decoded, clock, part, PHASE_FINDING)


def _phases(found: Found) -> Phases:
    """Each phase on its own time base, where it follows the schedule a little differently than on the run's
    grid, and its short holes filled."""
    cold, hot = phase_table(found.cold_file, found.cold_phase), phase_table(found.hot_file, found.hot_phase)
    found = replace(found,
                    cold_phase=replace(found.cold_phase,
                                       **following(cold[names.VEHICLE_SPEED].to_numpy(), DT_S, found.cycle)),
                    hot_phase=replace(found.hot_phase,
                                      **following(hot[names.VEHICLE_SPEED].to_numpy(), DT_S, found.cycle)))
    cold, cold_filled = checked(cold, "cold", found.cold_file.path)
    hot, hot_filled = checked(hot, "hot", found.hot_phase.source)
    return Phases(found, cold, hot, (cold_filled, hot_filled))


def _inputs(phases: Phases, engine: EngineData, bags: Bags) -> Inputs:
    """What the model reads of both phases, with the engine file's wall node driven by the ECU's fuel."""
    density = bags.density_kg_per_l or engine.fuel.density_kg_per_l
    cold_ecu, hot_ecu = ecu_fuel(phases.cold, density, DT_S), ecu_fuel(phases.hot, density, DT_S)
    cold = _with_wall(phase_inputs(phases.cold), engine, cold_ecu, bags.cold_g)
    hot = _with_wall(phase_inputs(phases.hot), engine, hot_ecu, bags.hot_g)
    return Inputs(ModelInputs(cold, hot, bags.hot_g, DT_S), cold_ecu, hot_ecu, density)


def _with_wall(inputs: PhaseInputs, engine: EngineData, fuel: MeasuredFuel | None, bag_g: float) -> PhaseInputs:
    """The phase with the wall node's temperature (models/wall_estimate.py), fed by the ECU's fuel scaled to
    the bag, where the engine file has the node and the run the fuel."""
    if engine.heat.wall is None or fuel is None or not fuel.ecu_total_g > 0:
        return inputs
    fuel_power_w = fuel.ecu_g_s * (bag_g / fuel.ecu_total_g) / G_PER_KG * engine.fuel.lhv_j_per_kg
    return replace(inputs, wall_estimate_degc=wall_degc(engine.heat.wall, fuel_power_w, inputs.coolant_degc,
                                                        inputs.oil_degc, DT_S))


def _models(phases: Phases, inputs: Inputs, engine: EngineData, options: ModelOptions) -> Modelled:
    """The paper's model with the options given, the shares under each choice not taken, the intervals'
    scenarios and the bags' sampling half-width."""
    found, model_inputs = phases.found, inputs.model
    engine, options = _measured_evo(engine, model_inputs.hot), with_walls_chosen(options, model_inputs.cold,
                                                                                 model_inputs.hot)
    engine, data_map = _hot_map(options, engine, model_inputs, inputs.hot_ecu, found.hot_phase.source,
                                lambda: stabilised(found.cold_file, found.cold_phase, found.cycle, model_inputs.hot,
                                                   inputs.density_kg_per_l))
    with _naming_file(found.cold_file.path):
        model = run_model(model_inputs, engine, options)
    alternatives = alternative_shares(model_inputs, engine, options)
    scenarios = scenario_curves(model_inputs, engine, replace(options, viscosity_exponent=model.viscosity_exponent),
                                engine.friction.viscosity_exponent_sigma,
                                {} if data_map is None else {"data map, slopes -1.96 sigma": data_map.low,
                                                             "data map, slopes +1.96 sigma": data_map.high})
    assert engine.fuel.fuel_map is not None  # the engine file's, or fitted by _hot_map where it had none
    sampling_g = sampling_halfwidth_g(model_inputs.cold, model_inputs.hot, engine.fuel.fuel_map, model.hot_scale, DT_S)
    return Modelled(engine, options, model, data_map, alternatives, scenarios, sampling_g)


def _analysis(phases: Phases, inputs: Inputs, modelled: Modelled, bags: Bags) -> Analysis:
    """The facts of the steps above, with the data's and the model's notes, as one Analysis."""
    found, engine, data_map = phases.found, modelled.engine, modelled.data_map
    notes = data_notes(found, (phases.cold, phases.hot), engine, bags, (inputs.cold_ecu, inputs.hot_ecu),
                       phases.filled)
    notes += model_notes(engine, bags, modelled.model)
    notes += [f"engine file {engine.path.name}: {fallback}" for fallback in engine.provenance.fallbacks]
    notes += [data_map.sentence()] if data_map is not None else []
    qualities = {prepared.path.name: prepared.decoded.quality for prepared in found.files}
    return Analysis(cold_path=found.cold_file.path, hot_path=found.hot_phase.source, engine=engine, bags=bags,
                    dt_s=DT_S, cold_phase=found.cold_phase, hot_phase=found.hot_phase, cold=phases.cold,
                    hot=phases.hot, model=modelled.model, inputs=inputs.model, cold_ecu=inputs.cold_ecu,
                    hot_ecu=inputs.hot_ecu, frame_quality=qualities, cycle=found.cycle, notes=tuple(notes),
                    alternatives=modelled.alternatives, scenarios=modelled.scenarios, sampling_g=modelled.sampling_g,
                    clock=found.cold_file.clock, data_map=data_map,
                    calibration=calibration_snapshot(found.cold_file.loaded.events))


def _hot_map(options: ModelOptions, engine: EngineData, inputs: ModelInputs, hot_ecu: MeasuredFuel | None,
             hot_path: Path, phase2: Callable[[], Stabilised | None]) -> tuple[EngineData, DataMap | None]:
    """The engine with the hot map fitted on the hot phase and the stabilised phase's warm rows where the run
    has one (``--hot-map data``, or by itself where the engine file has no [fuel_map]), or as it is."""
    automatic = engine.fuel.fuel_map is None
    if options.hot_map != "data" and not automatic:
        return engine, None
    if hot_ecu is None:
        why = f"{engine.path.name} has no [fuel_map], and fitting one" if automatic else "--hot-map data"
        raise DataError(f"{hot_path}: {why} needs the ECU's fuel flow ({names.INJ_FUEL} or "
                        f"{names.FUEL_COUNTER}) in the hot phase")
    extra = phase2()
    fitted = fit_hot_map(*joined(inputs.hot, hot_ecu.ecu_g_s, extra), float(np.max(engine.fuel.full_load_nm)))
    return engine.changed(("fuel.fuel_map", fitted.fuel_map)), replace(fitted, automatic=automatic,
                                                                        stabilised_rows=extra.warm_rows if extra else 0)


def _measured_evo(engine: EngineData, hot: PhaseInputs) -> EngineData:
    """Without the engine file's hot EVO (engine_defaults.EVO_SENTENCE), the hot phase's own median."""
    if np.isfinite(engine.valves.evo_hot_deg):
        return engine
    evo = hot.evo_deg[np.isfinite(hot.evo_deg)]
    if evo.size == 0:
        raise DataError(f"{engine.path.name} has no [valves] evo_hot_deg and the hot phase no {names.EVO}")
    return engine.changed(("valves.evo_hot_deg", float(np.median(evo))))


def _simulated_or_stop(loaded: LoadedRun) -> None:
    """The simulated vehicle's engine file is the default only for the simulated vehicle: for
    another car it would make up the engine, and the report would not say so."""
    if loaded.from_simulator:
        return
    who = (loaded.test.get("test") or {}).get("vehicle") or loaded.recorder.get("name") \
        or loaded.recorder.get("recorder") or "not named"
    raise DataError(f"{loaded.path}: not a run of `daq simulate` (vehicle: {who}), and no --engine given: the "
                    "simulated vehicle's engine file would stand in for this car's; give the lab's with --engine "
                    "(docs/engine-file.md)")


def residual_or_error(facts: LoopFacts, loop: LoopOptions = LoopOptions()) -> ResidualResult | str:
    """The residual loop's result, or why there is none (no ECU fuel signal, ...)."""
    try:
        return close_loop(facts, loop)
    except DataError as error:
        return str(error)


def alternative_shares(inputs: ModelInputs, engine: EngineData, options: ModelOptions) -> dict[str, dict[str, float]]:
    """Lubricant share under each friction temperature, EVVT share under each EVO form and hardware
    share under each wall temperature the phases allow, % of the hot bag: how much a share moves
    with a modelling choice the paper does not offer."""
    choices: list[tuple[str, str, tuple[str, ...]]] = [("friction_temperature", "lubricant", FRICTION_TEMPERATURES),
                                                       ("evo_loss", "catalyst_evvt", EVO_LOSSES)]
    walls = wall_temperatures(inputs.cold, inputs.hot)
    if len(walls) > 1:
        choices.append(("wall_temperature", "engine_hardware", walls))
    out: dict[str, dict[str, float]] = {effect: {} for _, effect, _ in choices}
    for key, effect, values in choices:
        for choice in values:
            choice_taken: dict[str, Any] = {key: choice}
            m = run_model(inputs, engine, replace(options, **choice_taken))
            out[effect][choice] = float(m.effect_g_s[effect].sum() * inputs.dt_s / inputs.hot_bag_g * 100.0)
    return out
