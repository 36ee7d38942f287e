"""The fleet table's columns: one schema for every row, finished or failed.

A failed run's row has its identity, its test metadata when the sidecar was readable,
and ``error``; every number is null. Fixed types let the per-run Parquet parts be
concatenated without reconciling schemas.
"""

from __future__ import annotations

import pyarrow as pa

from postproc.residual.candidates import LIBRARY
from postproc.results.analysis import DISTANCES_KM, EFFECTS

# Analysis.shares_pct()'s keys; operating_points is beyond the paper, not in model_total
SHARES = (*EFFECTS, "model_total", "measured", "operating_points")
INTERVAL_SHARES = (*EFFECTS, "operating_points")  # the shares with an interval (results/intervals.py)
DISTANCE_SHARES = (*EFFECTS, "total", "measured")  # Analysis.per_distance's keys, without "_pct"
CANDIDATES = tuple(c.name for c in LIBRARY)  # the residual loop's effects beyond the paper
RESIDUAL_METRICS = ("rms_before_pct", "rms_after_pct", "final_error_before_pct", "final_error_after_pct",
                    "operating_points_pct")  # summary.json's "residual" numbers


# The round kilometres a row keeps: the report's 1..5 km and every 5 km beyond, as far as a cycle's cold test goes
# (the WLTC's 23.3 km reaches 20 km); a run fills those within its own cycle, the rest stay null.
FLEET_DISTANCES_KM = (*DISTANCES_KM, 10.0, 15.0, 20.0, 25.0, 30.0)


def distance_column(share: str, km: float) -> str:
    """``lubricant`` at 2 km -> ``lubricant_pct_2km``: excess over a trip of that length started cold."""
    return f"{share}_pct_{km:g}km"


def _phase_columns(role: str) -> list[tuple[str, pa.DataType]]:
    return [(f"{role}_start_s", pa.float64()), (f"{role}_end_s", pa.float64()),
            (f"{role}_distance_km", pa.float64()), (f"{role}_schedule_correlation", pa.float64()),
            (f"{role}_rms_speed_error_kmh", pa.float64()), (f"{role}_outside_tolerance_s", pa.float64())]


COLUMNS: list[tuple[str, pa.DataType]] = [
    ("run", pa.string()), ("run_name", pa.string()), ("file_size", pa.int64()), ("file_mtime_ns", pa.int64()),
    ("status", pa.string()), ("error_kind", pa.string()), ("error", pa.string()),
    # the test metadata (NAME.test.toml)
    ("vehicle", pa.string()), ("cycle", pa.string()), ("ambient_degc", pa.float64()), ("soak_s", pa.float64()),
    ("seed", pa.int64()), ("test_effects", pa.string()), ("fuel", pa.string()),
    ("bag_cold_g", pa.float64()), ("bag_hot_g", pa.float64()),
    ("metadata_missing", pa.list_(pa.string())),  # the test sheet's fields it lacks (vehicle, cycle, ...)
    *_phase_columns("cold"), *_phase_columns("hot"), ("hot_engine_off_before_s", pa.float64()),
    # each effect's share of the cold phase's excess, % of the hot bag (summary.json's increase_pct)
    *[(f"{s}_pct", pa.float64()) for s in SHARES],
    *[(f"{s}_{end}_pct", pa.float64()) for s in INTERVAL_SHARES for end in ("lo", "hi")],  # summary's interval_pct
    *[(distance_column(s, km), pa.float64()) for km in FLEET_DISTANCES_KM for s in DISTANCE_SHARES],
    # the cycle analysed, its phases and where each ends in the cold test (km): each run's own distances
    ("cycle_analysed", pa.string()), ("phase_names", pa.list_(pa.string())), ("phase_ends_km", pa.list_(pa.float64())),
    ("hot_scale", pa.float64()), ("viscosity_exponent", pa.float64()), ("ua_w_per_k", pa.float64()),
    ("measured_source", pa.string()),
    # the residual loop (summary.json's "residual"): what the measured curve has beyond the model
    ("residual_error", pa.string()), *[(f"residual_{m}", pa.float64()) for m in RESIDUAL_METRICS],
    ("residual_unexplained", pa.bool_()), ("residual_added_effects", pa.list_(pa.string())),
    *[(f"residual_{c}_{k}", pa.float64()) for c in CANDIDATES for k in ("pct", "sigma_pct")],
    ("residual_shape", pa.list_(pa.string())),
    # data quality: counts, flags, and the report's notes
    ("coolant_start_degc", pa.float64()), ("frames_invalid", pa.int64()), ("frames_lost", pa.int64()),
    ("error_frames", pa.int64()), ("unknown_id_frames", pa.int64()),
    ("dq_frames_lost", pa.bool_()), ("dq_frames_invalid", pa.bool_()), ("dq_off_schedule", pa.bool_()),
    ("dq_not_cold_start", pa.bool_()), ("dq_no_ecu_fuel", pa.bool_()),
    ("dq_note_count", pa.int64()), ("dq_notes", pa.list_(pa.string())),
    # where and how it ran
    ("worker", pa.string()), ("worker_pid", pa.int64()), ("duration_s", pa.float64()),
    ("cpu_s", pa.float64()),  # the worker process's CPU time over the task, its other threads included
    ("worker_rss_mb", pa.float64()), ("worker_peak_rss_mb", pa.float64()),
]
SCHEMA = pa.schema(COLUMNS)
