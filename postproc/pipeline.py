"""``analyse()``: one run (or a cold and a hot file) to an ``Analysis``, in one direction.

load -> decode -> align on 10 Hz -> find the phases -> the paper's models -> Analysis.
The command line and a batch runner both call this; it prints nothing and reports
progress through an optional callback, so it runs the same under rich or Dask.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from coldphase.errors import DataError
from postproc import names, quality
from postproc.align import DT_S
from postproc.analysis import Analysis
from postproc.engine_file import EngineData, load_engine
from postproc.intervals import I_RANGE, sampling_halfwidth_g, scenario_curves
from postproc.load import bags_of
from postproc.measured import MeasuredFuel, ecu_fuel
from postproc.models.cold_phase import PhaseInputs, run_model, wall_temperatures
from postproc.models.wall_estimate import G_PER_KG, wall_degc
from postproc.phases import Phase, find_phase, find_phases, following
from postproc.prepare import Prepared, Progress, prepare, silent
from postproc.schedule import KMH_PER_MPS

RUNNING_RPM = 300.0
PHASE_FINDING = (names.VEHICLE_SPEED, names.ENGINE_RUNNING)  # what the whole-run table needs


def _phase_table(prepared: Prepared, phase: Phase) -> pd.DataFrame:
    """The phase on its own time base (row k is k dt after its start), with the distance driven."""
    rows = prepared.window(phase.start_s, phase.rows)
    rows.insert(0, "time_in_phase_s", np.arange(phase.rows) * DT_S)
    speed_kmh = np.nan_to_num(rows[names.VEHICLE_SPEED].to_numpy())
    rows.insert(1, "distance_km", np.cumsum(speed_kmh) * DT_S / KMH_PER_MPS / 1000.0)
    return rows


def _checked(rows: pd.DataFrame, role: str, source: Path) -> dict[str, int]:
    """Fill short holes in the model's inputs (in place); a signal missing altogether is an error."""
    filled = {}
    for name in names.REQUIRED_FOR_MODEL + (names.SPARK_RETARD,):
        if name not in rows or rows[name].notna().sum() == 0:
            raise DataError(f"{source}: the {role} phase has no {name}: the model needs "
                            f"{', '.join(names.REQUIRED_FOR_MODEL)}")
        missing = int(rows[name].isna().sum())
        if missing:
            rows[name] = rows[name].interpolate(limit_direction="both")
            filled[name] = missing
    return filled


def _inputs(rows: pd.DataFrame, engine: EngineData, fuel: MeasuredFuel | None, bag_g: float) -> PhaseInputs:
    """What the model reads of one phase; ``fuel`` (the ECU's, scaled to ``bag_g``) drives the wall estimate."""
    speed = rows[names.ENGINE_SPEED].to_numpy()
    if names.ENGINE_RUNNING in rows:
        running = np.nan_to_num(rows[names.ENGINE_RUNNING].to_numpy())
    else:
        running = (speed > RUNNING_RPM).astype(np.float64)
    cut = np.nan_to_num(rows[names.FUEL_CUTOFF].to_numpy()) if names.FUEL_CUTOFF in rows else 0.0
    oil, coolant = rows[names.OIL].to_numpy(), rows[names.COOLANT].to_numpy()
    estimate = None
    if engine.wall_node is not None and fuel is not None and fuel.ecu_total_g > 0:
        fuel_power_w = fuel.ecu_g_s * (bag_g / fuel.ecu_total_g) / G_PER_KG * engine.lhv_j_per_kg
        estimate = wall_degc(engine.wall_node, fuel_power_w, coolant, oil, DT_S)
    return PhaseInputs(speed, rows[names.ENGINE_TORQUE].to_numpy(), running * (1.0 - cut), oil, coolant,
                       rows[names.SPARK_RETARD].to_numpy(), rows[names.EVO].to_numpy(), _head_degc(rows), estimate)


HEAD_READING_FRACTION = 0.95  # a head thermocouple open for longer is not a wall temperature for eq. 10


def _head_degc(rows: pd.DataFrame) -> np.ndarray | None:
    """The head thermocouple through the phase (short holes bridged), or None where it is not fitted."""
    if names.HEAD not in rows or rows[names.HEAD].notna().mean() < HEAD_READING_FRACTION:
        return None
    return rows[names.HEAD].interpolate(limit_direction="both").to_numpy()


@contextmanager
def _naming_damage(prepared: Prepared) -> Iterator[None]:
    """A phase missing from a damaged file is most likely in the part the damage took: say so."""
    try:
        yield
    except DataError as error:
        if prepared.loaded.complete:
            raise
        lost = next((n for n in prepared.loaded.notes if "damaged" in n or "unreadable" in n or "cut" in n),
                    "it was not closed")
        raise DataError(f"{error} (the file is damaged and may have lost it: {lost})") from None


@contextmanager
def _naming_file(path: Path) -> Iterator[None]:
    try:
        yield
    except DataError as error:
        raise DataError(f"{path}: {error}") from None


def analyse(run_path: str | Path, engine_path: str | Path | None = None, *, hot_path: str | Path | None = None,
            evo_reference: str = "engine", viscosity_exponent: float | None = None,
            ua_w_per_k: float | None = None, progress: Progress | None = None,
            friction_temperature: str = "sump", evo_loss: str = "linear",
            wall_temperature: str = "coolant") -> Analysis:
    """The paper's cold-phase analysis of one FTP-75 recording, or of a cold and a separate hot file.

    ``engine_path`` None takes the simulated vehicle's engine file; ``viscosity_exponent``
    and ``ua_w_per_k`` override the engine file's (e.g. from ``postproc fit-friction``).
    ``friction_temperature`` ("sump" | "film") and ``evo_loss`` ("linear" | "polytropic")
    and ``wall_temperature`` ("coolant" | "head") choose beyond the paper (models/cold_phase.py);
    the other choice is kept beside it.
    """
    report = progress or silent
    cold_path = Path(run_path)
    engine = load_engine(engine_path)
    if hot_path is None:
        cold_file = hot_file = prepare(cold_path, report, (0.0, 0.8), PHASE_FINDING)
        report("finding the phases", 0.8)
        with _naming_damage(cold_file):
            cold_phase, hot_phase = find_phases(cold_file.table, cold_path, DT_S, cold_file.engine_starts_s())
    else:
        hot_path = Path(hot_path)
        cold_file = prepare(cold_path, report, (0.0, 0.4), PHASE_FINDING)
        hot_file = prepare(hot_path, report, (0.4, 0.4), PHASE_FINDING)
        report("finding the phases", 0.8)
        with _naming_damage(cold_file):
            cold_phase = find_phase(cold_file.table, cold_path, DT_S, cold_file.engine_starts_s(), "cold")
        with _naming_damage(hot_file):
            hot_phase = find_phase(hot_file.table, hot_path, DT_S, hot_file.engine_starts_s(), "hot")
    hot_path = hot_phase.source

    test = cold_file.loaded.test
    bags = bags_of(test, str(cold_path), hot_file.loaded.test if hot_file is not cold_file else None)
    density = bags.density_kg_per_l or engine.density_kg_per_l

    cold = _phase_table(cold_file, cold_phase)
    hot = _phase_table(hot_file, hot_phase)
    # On its own time base a phase follows the schedule a little differently than on the run's grid.
    cold_phase = replace(cold_phase, **following(cold[names.VEHICLE_SPEED].to_numpy(), DT_S))
    hot_phase = replace(hot_phase, **following(hot[names.VEHICLE_SPEED].to_numpy(), DT_S))
    filled_cold = _checked(cold, "cold", cold_path)
    filled_hot = _checked(hot, "hot", hot_path)

    report("running the model", 0.9)
    cold_ecu, hot_ecu = ecu_fuel(cold, density, DT_S), ecu_fuel(hot, density, DT_S)
    cold_in, hot_in = _inputs(cold, engine, cold_ecu, bags.cold_g), _inputs(hot, engine, hot_ecu, bags.hot_g)
    choices = {"friction_temperature": friction_temperature, "evo_loss": evo_loss, "wall_temperature": wall_temperature}
    with _naming_file(cold_path):
        model = run_model(cold_in, hot_in, engine, bags.hot_g, DT_S, evo_reference, viscosity_exponent, ua_w_per_k,
                          **choices)
    alternatives = alternative_shares(cold_in, hot_in, engine, bags.hot_g, evo_reference, viscosity_exponent,
                                      ua_w_per_k, choices)
    scenarios = scenario_curves(cold_in, hot_in, engine, bags.hot_g, DT_S, evo_reference, model.viscosity_exponent,
                                ua_w_per_k, choices, engine.viscosity_exponent_sigma)
    sampling_g = sampling_halfwidth_g(cold_in, hot_in, engine.fuel_map, model.hot_scale, DT_S)

    notes = _notes(cold_file, hot_file, cold_phase, hot_phase, cold, hot, engine.evo_hot_deg, bags,
                   cold_ecu, hot_ecu, filled_cold, filled_hot)
    notes += quality.operating_point_notes("cold", cold, engine) + quality.operating_point_notes("hot", hot, engine)
    if not I_RANGE[0] <= model.viscosity_exponent <= I_RANGE[1]:
        notes.append(f"the viscosity exponent i = {model.viscosity_exponent:g} is outside the documented range "
                     f"{I_RANGE[0]:g}..{I_RANGE[1]:g} (postproc/intervals.py): the lubricant share is not a result")
    if bags.lhv_j_per_kg is not None and abs(bags.lhv_j_per_kg / engine.lhv_j_per_kg - 1) > 0.01:
        notes.append(f"the test's fuel LHV {bags.lhv_j_per_kg / 1e6:.2f} MJ/kg differs from the engine file's "
                     f"{engine.lhv_j_per_kg / 1e6:.2f} MJ/kg; eq. 10 uses the engine file's")
    qualities = {cold_path.name: cold_file.decoded.quality}
    if hot_file is not cold_file:
        qualities[hot_path.name] = hot_file.decoded.quality
    report("done", 1.0)
    return Analysis(cold_path, hot_path, engine, bags, DT_S, cold_phase, hot_phase, cold, hot, model,
                    cold_ecu, hot_ecu, qualities, notes, alternatives, scenarios, sampling_g, (cold_in, hot_in))


def alternative_shares(cold: PhaseInputs, hot: PhaseInputs, engine, hot_bag_g: float, evo_reference: str,
                       viscosity_exponent: float | None, ua_w_per_k: float | None,
                       choices: dict[str, str]) -> dict[str, dict[str, float]]:
    """Lubricant share under each friction temperature, EVVT share under each EVO form and hardware
    share under each wall temperature the phases allow, % of the hot bag: how much a share moves
    with a modelling choice the paper does not offer."""
    options = [("friction_temperature", "lubricant", ("sump", "film")),
               ("evo_loss", "catalyst_evvt", ("linear", "polytropic"))]
    walls = wall_temperatures(cold, hot)
    if len(walls) > 1:
        options.append(("wall_temperature", "engine_hardware", walls))
    out: dict[str, dict[str, float]] = {effect: {} for _, effect, _ in options}
    for key, effect, values in options:
        for choice in values:
            m = run_model(cold, hot, engine, hot_bag_g, DT_S, evo_reference, viscosity_exponent, ua_w_per_k,
                          **(choices | {key: choice}))
            out[effect][choice] = float(m.effect_g_s[effect].sum() * DT_S / hot_bag_g * 100.0)
    return out


def _notes(cold_file: Prepared, hot_file: Prepared, cold_phase: Phase, hot_phase: Phase, cold: pd.DataFrame,
           hot: pd.DataFrame, evo_hot_deg: float, bags, cold_ecu, hot_ecu, filled_cold: dict[str, int],
           filled_hot: dict[str, int]) -> list[str]:
    files = [cold_file] if hot_file is cold_file else [cold_file, hot_file]
    notes = []
    for prepared in files:
        label = prepared.loaded.path.name
        notes += [f"{label}: {n}" for n in prepared.loaded.notes + prepared.decoded.notes]
        notes += quality.frame_notes(label, prepared.decoded.quality)
        notes += quality.recorder_notes(label, prepared.loaded.events, prepared.loaded.origin_ns)
    test = cold_file.loaded.test.get("test") or {}
    ambient = test.get("ambient_degC")
    soak = test.get("soak_s")
    notes += quality.phase_notes(cold_phase, cold, ambient if isinstance(ambient, (int, float)) else None, None)
    notes += quality.phase_notes(hot_phase, hot, None, soak if isinstance(soak, (int, float)) else None)
    notes += quality.hot_phase_notes(hot, evo_hot_deg)
    notes += quality.filled_notes("cold", filled_cold, DT_S) + quality.filled_notes("hot", filled_hot, DT_S)
    notes += quality.fuel_notes(cold_ecu, hot_ecu, bags)
    return notes
