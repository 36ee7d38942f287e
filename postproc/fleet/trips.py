"""The cold penalty of a trip of any length, from each run's per-distance shares.

Within the cold test (FTP-75 phase 1, 5.8 km; a WLTC, 23.3 km; each run's own cycle) a
trip of d km started cold pays the share measured over its first d km
(``Analysis.per_distance``). A longer trip is assumed to be warm after the cold test: it
pays the test's excess grams spread over d km, share * L / d with L the run's own cold-test
distance. That is a lower bound, since warm-up goes on a little beyond a short test.
Runs of different cycles are grouped by cycle (``groups``): a median over an FTP-75 and a
WLTC would mix two distances and two traces.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc.batch.schema import FLEET_DISTANCES_KM, distance_column

# Share of daily trips shorter than a length, for urban use (the figures).
URBAN_TRIPS = {12.0: 0.2, 24.0: 0.4}
BANDS = ((-np.inf, 5.0, "below 5 °C"), (5.0, 20.0, "5 to 20 °C"), (20.0, np.inf, "20 °C and above"))
SHARE_AT_END = {"total": "model_total_pct"}  # per-distance key -> the whole phase's column, where the names differ


def phase_share(table: pd.DataFrame, share: str) -> pd.Series:
    """Each run's ``share`` over the whole cold phase, % of the hot bag."""
    return table[SHARE_AT_END.get(share, f"{share}_pct")]


def penalty_pct(table: pd.DataFrame, share: str, trip_km: float) -> pd.Series:
    """Each run's ``share`` (an effect, "total" or "measured") for a trip of ``trip_km`` started cold.

    Within the cold test: at the per-distance points the run's cycle reaches (1..5 km, every 5 km
    beyond) and its end, linear between two of them (a 12 km trip inside a WLTC); NaN before 1 km.
    From the cold test's end on: its excess spread over the trip.
    """
    end_km = table["cold_distance_km"]
    beyond = phase_share(table, share) * end_km / trip_km
    return beyond.where(trip_km >= end_km, _within(table, share, trip_km))


def _within(table: pd.DataFrame, share: str, trip_km: float) -> pd.Series:
    """The per-distance share at ``trip_km``, each run on its own points (round km and the test's end)."""
    km = np.array(FLEET_DISTANCES_KM)
    columns = [distance_column(share, d) for d in FLEET_DISTANCES_KM]
    values = table.reindex(columns=columns).to_numpy(dtype=float)
    ends, at_end = table["cold_distance_km"].to_numpy(dtype=float), phase_share(table, share).to_numpy(dtype=float)
    out = np.full(len(table), np.nan)
    for row, (shares, end, last) in enumerate(zip(values, ends, at_end)):
        known = np.isfinite(shares) & (km < end)
        x, y = np.append(km[known], end), np.append(shares[known], last)
        if np.isfinite(x).all() and np.isfinite(y).all() and x[0] <= trip_km <= x[-1]:
            out[row] = float(np.interp(trip_km, x, y))
    return pd.Series(out, index=table.index)


def band_of(ambient_degc: pd.Series) -> pd.Series:
    """The ambient band's label per run (None without an ambient)."""
    labels = pd.Series(None, index=ambient_degc.index, dtype=object)
    for low, high, label in BANDS:
        labels[(ambient_degc >= low) & (ambient_degc < high)] = label
    return labels


def excess_g(table: pd.DataFrame) -> pd.Series:
    """Grams of extra fuel one cold start costs (the bags): the same whatever the trip's length."""
    return table["measured_pct"] / 100.0 * table["bag_hot_g"]


def cycle_of(table: pd.DataFrame) -> pd.Series:
    """Each run's cycle: the one analysed, else the test sheet's, else "cycle unknown"."""
    analysed = table["cycle_analysed"] if "cycle_analysed" in table else pd.Series(None, index=table.index)
    named = analysed.where(analysed.notna(), table["cycle"] if "cycle" in table else None)
    return named.where(named.notna() & (named != ""), "cycle unknown").astype(str)


def groups(table: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    """(cycle, ambient band, runs) for every pair that has runs, cycles in the order of their distance."""
    cycles, bands = cycle_of(table), band_of(table["ambient_degc"])
    by_length = table.groupby(cycles)["cold_distance_km"].median().sort_values(kind="stable")
    return [(cycle, label, table[(cycles == cycle) & (bands == label)])
            for cycle in by_length.index for _, _, label in BANDS if ((cycles == cycle) & (bands == label)).any()]


def phase_ends(runs: pd.DataFrame) -> list[tuple[str, float]]:
    """A cycle's phases and where each ends (km, the median run's), from the rows' ``phase_ends_km``."""
    if "phase_ends_km" not in runs:
        return []
    lists = [list(v) for v in runs["phase_ends_km"] if isinstance(v, (list, tuple, np.ndarray)) and len(v)]
    names = next((list(v) for v in runs.get("phase_names", []) if isinstance(v, (list, tuple, np.ndarray))), [])
    if not lists or any(len(v) != len(lists[0]) for v in lists) or len(names) != len(lists[0]):
        return []
    return list(zip(map(str, names), np.median(np.array(lists, dtype=float), axis=0).tolist()))
