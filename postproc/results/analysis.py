"""What one analysis is, as records: the facts (``Analysis``), what follows from them (``Derived``),
Table 1's rows (``TableRow``) and the one ``Outcome`` every renderer reads.

The orchestrator builds an Analysis once from the pipeline's and the models' results and
never changes it; ``results.derive`` computes the shares, intervals, per-distance and
per-phase values from it once (pure functions in ``shares``, ``distances`` and ``table``);
the residual loop reads ``LoopFacts`` taken from both and its result travels beside them in
the Outcome. Renderers (report page, summary.json, CSVs, the batch row, hence the fleet
page, compare) read an Outcome and compute nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from postproc.engine_file import EngineData
from postproc.models.cold_phase import EFFECTS, ModelInputs, ModelResult
from postproc.models.data_map import DataMap
from postproc.pipeline.types import Bags, ClockFit, FrameQuality, MeasuredFuel, Phase
from postproc.residual.result import ResidualResult
from postproc.results.closure import Closure
from postproc.pipeline.diagnostics import COLD_START_MAX_EXCESS_K
from postproc.schedule import Cycle

# What renderers take from here (Phase: the type of the Analysis's phases, for their signatures).
__all__ = ["DISTANCES_KM", "EFFECTS", "NEAR_KM", "Analysis", "Derived", "Outcome", "Phase", "TableRow",
           "not_cold_start"]

DISTANCES_KM = (1.0, 2.0, 3.0, 4.0, 5.0)  # plus each phase's end (FTP-75: six in all) and every 5 km beyond
FURTHER_EVERY_KM = 5.0
NEAR_KM = 0.1  # a round kilometre this close to a phase's end is that end


@dataclass(frozen=True, kw_only=True)
class TableRow:
    """One row of Table 1 (or beside it), keyed: report/labels.py names it, the paper's column included.

    ``key``: "cold_bag", "hot_bag", "hot_simulation", "hot_simulation_adjusted", an effect of EFFECTS,
    "operating_points", or a residual-loop candidate's name; ``choice`` (what, value) marks a row under a
    modelling choice not taken, beside the effect ``key``; ``candidate`` the added effect's label."""

    key: str
    fuel_g: float
    increase_pct: float  # against the hot bag
    note: str = ""
    choice: tuple[str, str] | None = None
    candidate: str = ""


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """One cold/hot pair, analysed: facts only. Phase tables share their row index: row k is k dt into each phase."""

    cold_path: Path
    hot_path: Path
    engine: EngineData
    bags: Bags
    dt_s: float
    cold_phase: Phase
    hot_phase: Phase
    cold: pd.DataFrame  # the cold phase's aligned signals, with time_in_phase_s
    hot: pd.DataFrame
    model: ModelResult
    inputs: ModelInputs  # what the model read of the cold and the hot phase
    cold_ecu: MeasuredFuel | None
    hot_ecu: MeasuredFuel | None
    frame_quality: dict[str, FrameQuality]  # file name -> what the checks found
    cycle: Cycle  # the cycle driven; its analysed phases split the cold test
    notes: tuple[str, ...] = ()  # data-quality notes, one sentence each
    alternatives: dict[str, dict[str, float]]  # effect -> choice -> share, %
    scenarios: dict[str, dict[str, np.ndarray]]  # intervals.scenario_curves
    sampling_g: np.ndarray | None = None  # intervals.sampling_halfwidth_g: the operating points' row sampling
    clock: ClockFit | None = None  # the ECU's variables from a second file: how its clock was put on the log's
    data_map: DataMap | None = None  # --hot-map data: the hot map fitted on the hot phase (engine.fuel.fuel_map)
    calibration: dict | None = None  # the ECU parameters in force at the start (daq record's snapshot)


@dataclass(frozen=True, kw_only=True)
class Derived:
    """What follows from an Analysis (results.derive), computed once: shares and their intervals, % of the hot bag."""

    effect_g: dict[str, float]
    shares_pct: dict[str, float]  # each effect, model_total, measured (bags), operating_points where there is one
    closure: Closure  # the paper's bag-closing UA, bounded: a check on the split, not a result
    joint_pct: dict[str, dict]  # effects the data cannot separate, with their sum's interval (structural.py)
    intervals_pct: dict[str, tuple[float, float]]  # [lo, hi] of each effect's and the operating points' share
    interval_levels_pct: dict[str, dict[str, tuple[float, float]]]  # nominal level ("50", "80", "95") -> the same
    lacks_pct: dict[str, dict[str, float]]  # what the engine file lacks -> each share's interval width it costs, pt
    open_pct: list[dict[str, Any]]  # what the data leave open: each share's width it costs, pt, what would settle it
    flows: pd.DataFrame  # g/s per row: the adjusted hot simulation, each effect's step, the model's, the ECU's
    curves: pd.DataFrame  # cumulative increase per effect over time in phase (the paper's Fig. 7)
    coolant_start_degc: float | None  # the cold phase's first coolant reading: how cold the start was
    phase_ends_km: tuple[tuple[str, float], ...]  # each analysed phase: its label and the distance at its end
    hot_simulation_g: float  # the hot map along the hot phase's operating points, before scaling to the bag
    distance_ends: tuple[tuple[float, str], ...]  # where per_distance stops (km, label; "" for a round km)
    per_distance: tuple[dict[str, float], ...]
    per_phase: tuple[dict[str, float | str], ...]
    table: tuple[TableRow, ...]  # the paper's Table 1
    beyond_rows: tuple[TableRow, ...]  # rows the paper has no term for, each its own share


@dataclass(frozen=True, kw_only=True)
class Outcome:
    """Everything a report says about one run, assembled once by the orchestrator."""

    analysis: Analysis
    derived: Derived
    residual: ResidualResult | None  # the residual loop's result
    residual_error: str | None  # why there is none (no ECU fuel signal, ...)
    loop_table: tuple[TableRow, ...]  # Table 1 with the effects the loop added (the table itself when none)
    validation: dict[str, Any] | None = None  # postproc/validate.py: the catalyst rows against heating off


def not_cold_start(coolant_start_degc: float | None, ambient_degc: float | None) -> bool:
    """The coolant started more than COLD_START_MAX_EXCESS_K above the test's ambient."""
    return (coolant_start_degc is not None and ambient_degc is not None
            and coolant_start_degc - ambient_degc > COLD_START_MAX_EXCESS_K)
