"""What the residual loop reads of one analysed run: facts only, handed in, never written.

The loop is given these and returns its own ``ResidualResult``; it never sees (or changes)
the ``Analysis`` they were taken from, so the results package may hold the loop's result
without the loop importing it back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from postproc.engine_file import EngineData
from postproc.models.cold_phase import ModelInputs, ModelResult
from postproc.pipeline.types import Bags, MeasuredFuel


@dataclass(frozen=True, kw_only=True)
class LoopFacts:
    """The two phase tables (row k = k dt into each), the model's per-row flows and what they came from."""

    cold_name: str  # the cold file's name, for the one-line errors
    engine: EngineData
    bags: Bags
    dt_s: float
    cold: pd.DataFrame
    hot: pd.DataFrame
    model: ModelResult
    inputs: ModelInputs
    cold_ecu: MeasuredFuel | None
    hot_ecu: MeasuredFuel | None
    scenarios: dict[str, dict[str, np.ndarray]]  # results.intervals.scenario_curves
    flows: pd.DataFrame  # results.shares.flows: g/s per row
    time_in_phase_s: np.ndarray  # start of each row
    cold_distance_km: np.ndarray  # cold-phase distance at the end of each row
    intervals_pct: dict[str, tuple[float, float]] = field(default_factory=dict)  # Table 1's 95 % [lo, hi] per row
    lack_sigma_g: float = 0.0  # the largest sigma the engine file's lacks leave on the cumulative excess (derive.py)
