"""``summary.json`` and the CSVs: the numbers of the report, for machines.

Each effect is its own additive share in percent of the hot-phase fuel (the hot bag),
so the four add up to ``model_total``; ``measured`` is the bags' cold/hot - 1.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from postproc.report.residual import summary_entry as residual_entry
from postproc.report.labels import row_label
from postproc.results.analysis import EFFECTS, Outcome, TableRow

if TYPE_CHECKING:
    from postproc.results.analysis import Phase

SUMMARY_NAME = "summary.json"
FLOAT_FORMAT = "%.6g"
CSV_NAMES = {"cold": "cold_phase.csv", "hot": "hot_phase.csv", "effects": "effects.csv", "phases": "phases.csv"}


def _phase(phase: Phase, schedule_km: float) -> dict[str, Any]:
    return {"file": str(phase.source), "start_s": round(phase.start_s, 3), "end_s": round(phase.end_s, 3),
            "distance_km": round(phase.distance_km, 4), "schedule_distance_km": round(schedule_km, 4),
            "schedule_correlation": round(phase.correlation, 5), "rms_speed_error_kmh": round(phase.rms_error_kmh, 3),
            "outside_tolerance_s": phase.outside_tolerance_s,
            "engine_start_s": phase.key_on_s, "engine_off_before_s": phase.engine_off_before_s}


def _finite(value: Any) -> Any:
    """JSON has no NaN: None instead, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def _rows(rows: tuple[TableRow, ...], o: Outcome) -> list[dict[str, Any]]:
    return [{"row": row_label(r, o.analysis.cycle), "fuel_g": round(r.fuel_g, 3),
             "increase_pct": round(r.increase_pct, 4), "note": r.note} for r in rows]


def summary(o: Outcome) -> dict[str, Any]:
    a, d = o.analysis, o.derived
    shares = d.shares_pct
    cycle = a.cycle
    return _finite({
        "cycle": {"name": cycle.name, "label": cycle.label,
                  "phases": [{"name": p.name, "label": p.label, "start_s": p.start_s, "end_s": p.end_s}
                             for p in cycle.analysed]},
        "phases": {"cold": _phase(a.cold_phase, cycle.distance_km()), "hot": _phase(a.hot_phase, cycle.distance_km())},
        "per_phase": [{k: v if isinstance(v, str) else round(v, 4) for k, v in row.items()} for row in d.per_phase],
        "increase_pct": {k: round(v, 4) for k, v in shares.items()},
        "per_distance": [{k: round(v, 4) for k, v in row.items()} for row in d.per_distance],
        "table1": _rows(d.table, o),
        "table1_beyond_paper": _rows(d.beyond_rows, o),
        "interval_pct": {k: [round(lo, 4), round(hi, 4)] for k, (lo, hi) in d.intervals_pct.items()},
        "interval_levels_pct": {level: {k: [round(lo, 4), round(hi, 4)] for k, (lo, hi) in iv.items()}
                                for level, iv in d.interval_levels_pct.items()},
        "interval_lacks_pct": d.lacks_pct,  # what the engine file lacks -> the pt of each interval's width it costs
        "interval_open_pct": d.open_pct,  # what the data leave open: the width it costs, what would settle it
        "alternatives_pct": a.alternatives,
        "joint_pct": d.joint_pct,
        "closure": d.closure.as_dict(),
        "bags_g": {"cold": a.bags.cold_g, "hot": a.bags.hot_g},
        "model": {"hot_simulation_g": round(d.hot_simulation_g, 3),
                  "hot_scale": round(a.model.hot_scale, 5), "viscosity_exponent": a.model.viscosity_exponent,
                  "ua_w_per_k": a.model.ua_w_per_k, "engine_file": str(a.engine.path),
                  "hot_map": a.data_map.as_dict() if a.data_map is not None else {"source": "engine file"},
                  "engine_fallbacks": list(a.engine.provenance.fallbacks),
                  "options": a.model.options.as_dict(),  # every choice as taken ("auto" walls made concrete)
                  "effects": list(EFFECTS)},
        "measured_source": a.cold_ecu.source if a.cold_ecu is not None else None,
        "clock_alignment": a.clock.as_dict() if a.clock is not None else None,
        "calibration": a.calibration,
        "validation": o.validation,
        "residual": residual_entry(o),
        "data_quality": {
            "notes": list(a.notes),
            "frames": {name: {"invalid": q.invalid, "lost": q.lost, "unknown_id_frames": sum(q.unknown_ids.values()),
                              "error_frames": q.error_frames,
                              "messages": {m.name: {"frames": m.frames, "valid": m.valid,
                                                    "bad_checksum": m.bad_checksum, "bad_dlc": m.bad_dlc,
                                                    "bad_counter": m.bad_counter, "lost": m.lost} for m in q.messages}}
                       for name, q in a.frame_quality.items()},
        },
    })


def write_summary(o: Outcome, out: Path) -> Path:
    path = out / SUMMARY_NAME
    path.write_text(json.dumps(summary(o), indent=1))
    return path


def write_csvs(o: Outcome, out: Path) -> list[Path]:
    """The two phases' aligned signals (10 Hz, same time in phase), the per-row model curves, the per-phase table."""
    a, d = o.analysis, o.derived
    effects = d.curves.drop(columns="time_in_phase_s")
    effects.columns = [f"{c}_cum_pct" if c != "cold_distance_km" else c for c in effects.columns]
    tables = {"cold": a.cold, "hot": a.hot, "effects": d.flows.join(effects), "phases": pd.DataFrame(list(d.per_phase))}
    paths = []
    for key, table in tables.items():
        path = out / CSV_NAMES[key]
        if all(dtype == np.float64 for dtype in table.dtypes):
            _write_floats(table, path)
        else:
            table.to_csv(path, index=False, float_format=FLOAT_FORMAT)
        paths.append(path)
    return paths


def _write_floats(table: pd.DataFrame, path: Path) -> None:
    """What ``table.to_csv(path, index=False, float_format=FLOAT_FORMAT)`` writes, byte for byte, 2.5 x faster:
    pandas formats each value through Python calls (0.25 s of a report); here one %-format makes a row, and
    NaN, which pandas writes as an empty field, becomes one afterwards: "%g" writes no other field beginning
    with "nan", so every ",nan" and every "nan" after a line's start is a NaN field (two replaces of the whole
    text, where splitting each line into its fields cost 0.12 s)."""
    header = io.StringIO()
    csv.writer(header, lineterminator="\n").writerow(table.columns)
    row = ",".join([FLOAT_FORMAT] * table.shape[1])
    body = "".join(["\n" + row % values for values in table.itertuples(index=False, name=None)])
    if table.isna().to_numpy().any():
        body = body.replace(",nan", ",").replace("\nnan", "\n")
    path.write_text(header.getvalue() + body[1:] + "\n" * bool(body), encoding="utf-8")
