"""One analysed run as one flat row of the fleet table, from the report's own ``summary()``.

Taking the numbers from ``summary()`` (not recomputing them, the residual loop's included:
``analyse()`` ran it once) is what makes a batch row equal, to the digit, to the
``summary.json`` of ``postproc report`` on the same run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coldphase.errors import UserError
from coldphase.runfile import read_run, sheet_of_run
from coldphase.runfile.base import parse_test_toml
from postproc.batch.schema import (DISTANCE_SHARES, FLEET_DISTANCES_KM, INTERVAL_SHARES, RESIDUAL_METRICS, SHARES,
                                   distance_column)
from postproc.report.summary import summary
from postproc.results.analysis import NEAR_KM, Outcome, not_cold_start


def _number(value: Any) -> float | None:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def _text(value: Any) -> str | None:
    return None if value is None else str(value)


def _test_metadata(run: Path) -> dict[str, Any]:
    """The test metadata as ``read_run`` sees it: NAME.test.toml, else the copy embedded in the run.

    ``Analysis`` does not keep it, so a run without its sidecar is read a second time here.
    """
    sidecar = sheet_of_run(run)
    if sidecar is not None:
        return parse_test_toml(sidecar.read_text(), str(sidecar))
    return read_run(run).metadata.get("test") or {}


# What a lab's test sheet is expected to say of a run ([test] and [fuel]; effects and seed are the simulator's).
LAB_METADATA = (("vehicle", "vehicle"), ("cycle", "cycle"), ("ambient_degc", "ambient_degC"), ("soak_s", "soak_s"),
                ("fuel", "fuel name"))


def _lacking(meta: dict[str, Any]) -> list[str]:
    """The test-sheet fields a row has no value for, by their names in NAME.test.toml."""
    return [label for column, label in LAB_METADATA if meta.get(column) is None]


def run_metadata(run: Path) -> tuple[dict[str, Any], str | None]:
    """Vehicle, cycle, ambient, ... of a run (``metadata_missing`` lists what the test sheet lacks),
    and why they are all missing if the sheet is unreadable."""
    try:
        meta = _test_metadata(run)
    except (OSError, UnicodeDecodeError, UserError) as error:
        return ({"metadata_missing": [label for _, label in LAB_METADATA]},
                f"no readable test metadata ({error.__class__.__name__}): vehicle, cycle and ambient unknown")
    test, fuel, bags = meta.get("test") or {}, meta.get("fuel") or {}, meta.get("bags") or {}
    effects, seed = test.get("effects"), test.get("seed")
    row = {"vehicle": _text(test.get("vehicle")), "cycle": _text(test.get("cycle")),
           "ambient_degc": _number(test.get("ambient_degC")), "soak_s": _number(test.get("soak_s")),
           "seed": seed if isinstance(seed, int) and not isinstance(seed, bool) else None,
           "test_effects": ",".join(map(str, effects)) if isinstance(effects, list) else None,
           "fuel": _text(fuel.get("name")), "bag_cold_g": _number(bags.get("phase1_fuel_g")),
           "bag_hot_g": _number(bags.get("phase3_fuel_g"))}
    return row | {"metadata_missing": _lacking(row)}, None


def _phase(role: str, phase: dict[str, Any]) -> dict[str, Any]:
    keys = ("start_s", "end_s", "distance_km", "schedule_correlation", "rms_speed_error_kmh", "outside_tolerance_s")
    return {f"{role}_{k}": phase[k] for k in keys}


def _quality(o: Outcome, s: dict[str, Any], ambient_degc: float | None) -> dict[str, Any]:
    frames = s["data_quality"]["frames"].values()
    counts = {key: sum(f[key] for f in frames) for key in ("invalid", "lost", "error_frames", "unknown_id_frames")}
    phases = s["phases"]
    notes = s["data_quality"]["notes"]
    return {"coolant_start_degc": o.derived.coolant_start_degc, "frames_invalid": counts["invalid"],
            "frames_lost": counts["lost"],
            "error_frames": counts["error_frames"], "unknown_id_frames": counts["unknown_id_frames"],
            "dq_frames_lost": counts["lost"] > 0, "dq_frames_invalid": counts["invalid"] > 0,
            "dq_off_schedule": phases["cold"]["outside_tolerance_s"] > 0 or phases["hot"]["outside_tolerance_s"] > 0,
            "dq_not_cold_start": not_cold_start(o.derived.coolant_start_degc, ambient_degc),
            "dq_no_ecu_fuel": s["measured_source"] is None, "dq_note_count": len(notes), "dq_notes": notes}


def _residual(entry: dict[str, Any] | None) -> dict[str, Any]:
    """The residual loop's findings: its fit metrics, the effects it added with their shares."""
    if not entry or "error" in entry:
        return {"residual_error": (entry or {}).get("error", "no residual in the summary")}
    row = {f"residual_{m}": entry[m] for m in RESIDUAL_METRICS}
    row |= {"residual_unexplained": entry["unexplained"], "residual_added_effects": entry["added_effects"],
            "residual_shape": entry["shape"]}
    for effect in entry["effects"]:
        row |= {f"residual_{effect['name']}_pct": effect["share_pct"],
                f"residual_{effect['name']}_sigma_pct": effect["share_sigma_pct"]}
    return row


def _distances(o: Outcome, s: dict[str, Any]) -> dict[str, Any]:
    """The per-distance shares at the round kilometres the run's cycle reaches, and its phases' ends; a phase
    ending within NEAR_KM of a round km stands for it, as in the report (the WLTC's high phase ends at 15.0 km)."""
    entries = s["per_distance"]
    row: dict[str, Any] = {}
    for km in FLEET_DISTANCES_KM:
        near = [e for e in entries if abs(e["distance_km"] - km) <= NEAR_KM]
        entry = near[0] if near and km < s["phases"]["cold"]["distance_km"] else None
        row |= {distance_column(k, km): entry.get(f"{k}_pct") if entry else None for k in DISTANCE_SHARES}
    ends = o.derived.phase_ends_km
    return row | {"cycle_analysed": o.analysis.cycle.name, "phase_names": [name for name, _ in ends],
                  "phase_ends_km": [km for _, km in ends]}


def analysis_row(o: Outcome, meta: dict[str, Any]) -> dict[str, Any]:
    """Every column a finished run fills; bags come from the Analysis (what the model used)."""
    s = summary(o)
    increase = s["increase_pct"]
    row: dict[str, Any] = {**meta, "status": "ok", "bag_cold_g": s["bags_g"]["cold"], "bag_hot_g": s["bags_g"]["hot"]}
    row |= _phase("cold", s["phases"]["cold"]) | _phase("hot", s["phases"]["hot"])
    row["hot_engine_off_before_s"] = s["phases"]["hot"]["engine_off_before_s"]
    row |= {f"{k}_pct": increase.get(k) for k in SHARES}
    for k in INTERVAL_SHARES:
        row[f"{k}_lo_pct"], row[f"{k}_hi_pct"] = s["interval_pct"].get(k, (None, None))
    row |= _distances(o, s)
    model = s["model"]
    row |= {"hot_scale": model["hot_scale"], "viscosity_exponent": model["viscosity_exponent"],
            "ua_w_per_k": model["ua_w_per_k"], "measured_source": s["measured_source"]}
    return row | _residual(s.get("residual")) | _quality(o, s, meta.get("ambient_degc"))
