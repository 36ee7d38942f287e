"""The cold penalty of a trip of any length, from each run's per-distance shares.

Within the cold phase (FTP-75 phase 1, 5.8 km) a trip of d km started cold pays the
share measured over its first d km (``Analysis.per_distance``). A longer trip is
assumed to be warm after the phase: it pays the phase's excess grams spread over d km,
share * L / d. That is a lower bound, since warm-up goes on a little into phase 2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc.batch.schema import distance_column
from postproc.results.analysis import DISTANCES_KM

# Share of daily trips shorter than a length, for urban use (the figures).
URBAN_TRIPS = {12.0: 0.2, 24.0: 0.4}
BANDS = ((-np.inf, 5.0, "below 5 °C"), (5.0, 20.0, "5 to 20 °C"), (20.0, np.inf, "20 °C and above"))
SHARE_AT_END = {"total": "model_total_pct"}  # per-distance key -> the whole phase's column, where the names differ


def phase_share(table: pd.DataFrame, share: str) -> pd.Series:
    """Each run's ``share`` over the whole cold phase, % of the hot bag."""
    return table[SHARE_AT_END.get(share, f"{share}_pct")]


def penalty_pct(table: pd.DataFrame, share: str, trip_km: float) -> pd.Series:
    """Each run's ``share`` (an effect, "total" or "measured") for a trip of ``trip_km`` started cold.

    Defined at the per-distance points (1..5 km) and from the phase's end on; NaN between.
    """
    end_km = table["cold_distance_km"]
    beyond = phase_share(table, share) * end_km / trip_km
    within = table[distance_column(share, trip_km)] if trip_km in DISTANCES_KM else np.nan
    return beyond.where(trip_km >= end_km, within)


def band_of(ambient_degc: pd.Series) -> pd.Series:
    """The ambient band's label per run (None without an ambient)."""
    labels = pd.Series(None, index=ambient_degc.index, dtype=object)
    for low, high, label in BANDS:
        labels[(ambient_degc >= low) & (ambient_degc < high)] = label
    return labels


def excess_g(table: pd.DataFrame) -> pd.Series:
    """Grams of extra fuel one cold start costs (the bags): the same whatever the trip's length."""
    return table["measured_pct"] / 100.0 * table["bag_hot_g"]
