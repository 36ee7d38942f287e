"""A dyno lab's engine characterization in its own JSON layout -> the engine file (docs/engine-file.md).

    python -m postproc.lab_engine engine.json --out engine.toml [--oil-nu40 46 --oil-nu100 8.8]
        [--evo-hot-deg D] [--viscosity-exponent I --viscosity-exponent-sigma S --ua W_PER_K]
        [--lockup-min-oil-degc T]

The lab's layout (one JSON object): ``displacement_m3``, ``lhv_j_per_kg``, ``fuel``,
``idle_speed_hot_rpm``, ``test_conditions`` (coolant and oil of the map), ``fuel_map``
(``speed_rpm``, ``brake_torque_nm``, ``fuel_g_per_s`` rows per speed, null above full load),
``full_load``, ``fmep_hot`` (motoring friction at ``oil_degC``, pumping and accessories
subtracted) and ``spark_retard_efficiency`` (fuel(MBT) / fuel(retarded) against retard).

What the layout does not hold comes from the command line, or is a documented placeholder
the report's later steps replace: i and UA from ``postproc fit-friction`` (fit with the
placeholder file: ``--write-engine ENGINE.toml`` writes them and every other reading of the fit
into a copy of it; or by hand with ``--viscosity-exponent/--ua``), the warm EVO from the lab's cam
timing (or the hot phase's measured ExhValveOpen, ``--evo-reference hot``).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from coldphase.errors import BadInputError, DiskFullError, UserError, os_reason
from coldphase.output_options import add_force, refuse_existing
from postproc.engine_file import load_engine

PLACEHOLDER_I = 0.25  # the paper's mid-range i, only until fit-friction has run
PLACEHOLDER_UA_W_PER_K = 100.0
PLACEHOLDER_EVO_DEG = -40.0


def _get(data: dict[str, Any], *keys: str) -> Any:
    value: Any = data
    for key in keys:
        if not isinstance(value, dict) or key not in value:
            raise BadInputError(f"lab engine file: missing {'.'.join(keys)}")
        value = value[key]
    return value


def _filled_map(torque: np.ndarray, table: list[list[float | None]]) -> np.ndarray:
    """Nulls above full load filled by extending each speed's last measured slope: the report
    clamps to the map's edge, and the drive stays below full load, so these cells only keep
    the bilinear interpolation next to full load from dropping to zero."""
    out = np.array([[np.nan if v is None else float(v) for v in row] for row in table])
    if out.shape[1] != torque.size:
        raise BadInputError(f"lab engine file: fuel_map rows have {out.shape[1]} values for {torque.size} torques")
    for row in out:
        ok = np.flatnonzero(np.isfinite(row))
        if ok.size < 2:
            raise BadInputError("lab engine file: a fuel_map speed has fewer than two measured torques")
        last, before = ok[-1], ok[-2]
        slope = (row[last] - row[before]) / (torque[last] - torque[before])
        gap = ~np.isfinite(row)
        row[gap] = row[last] + slope * (torque[gap] - torque[last])
    return np.maximum(out, 0.0)


def _toml_list(values) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in values) + "]"


@dataclass(frozen=True, kw_only=True)
class Additions:
    """What the lab's layout does not hold: the command line's values (None: a placeholder or nothing)."""

    oil_nu40: float | None = None
    oil_nu100: float | None = None
    evo_hot_deg: float | None = None
    viscosity_exponent: float | None = None
    viscosity_exponent_sigma: float | None = None
    ua_w_per_k: float | None = None
    lockup_min_oil_degc: float | None = None


def engine_toml(lab: dict[str, Any], added: Additions = Additions(), name: str = "lab engine") -> str:
    """The engine file's text for the lab's characterization ``lab``."""
    oil_nu40, oil_nu100, evo_hot_deg = added.oil_nu40, added.oil_nu100, added.evo_hot_deg
    viscosity_exponent, viscosity_exponent_sigma = added.viscosity_exponent, added.viscosity_exponent_sigma
    ua_w_per_k = added.ua_w_per_k
    lockup_min_oil_degc = added.lockup_min_oil_degc
    fmap = _get(lab, "fuel_map")
    speed = np.asarray(_get(fmap, "speed_rpm"), float)
    torque = np.asarray(_get(fmap, "brake_torque_nm"), float)
    table = _filled_map(torque, _get(fmap, "fuel_g_per_s"))
    fmep = _get(lab, "fmep_hot")
    sweep = _get(lab, "spark_retard_efficiency")
    eta_loss = 1.0 - np.asarray(_get(sweep, "relative_efficiency"), float)  # relative efficiency = fuel ratio
    conditions = lab.get("test_conditions") or {}
    lines = [
        "# Converted from the lab's characterization by postproc/lab_engine.py; placeholders are marked.",
        "[engine]", f"name = {json.dumps(name)}",
        f"displacement_m3 = {float(_get(lab, 'displacement_m3')):.6g}",
        f"cylinders = {int(lab.get('cylinders', 0))}",
        f"idle_rpm = {float(lab.get('idle_speed_hot_rpm', 800.0)):.6g}", "",
        "[fuel]", f"name = {json.dumps(str(lab.get('fuel', '')))}",
        f"lhv_mj_per_kg = {float(_get(lab, 'lhv_j_per_kg')) / 1e6:.6g}",
        f"density_kg_per_l = {float(lab.get('density_kg_per_l', 0.745)):.6g}", "",
        "[fuel_map]", f"speed_rpm = {_toml_list(speed)}", f"torque_nm = {_toml_list(torque)}",
        "fuel_g_per_s = [", *[f"  {_toml_list(row)}," for row in table], "]", "",
        "[full_load]", f"speed_rpm = {_toml_list(_get(lab, 'full_load', 'speed_rpm'))}",
        f"torque_nm = {_toml_list(_get(lab, 'full_load', 'brake_torque_nm'))}", "",
        "[friction]", f"reference_oil_degc = {float(_get(fmep, 'oil_degC')):.6g}",
        f"speed_rpm = {_toml_list(_get(fmep, 'speed_rpm'))}", f"fmep_hot_bar = {_toml_list(_get(fmep, 'fmep_bar'))}",
        f"viscosity_exponent = {PLACEHOLDER_I if viscosity_exponent is None else viscosity_exponent:.6g}"
        + ("  # PLACEHOLDER until postproc fit-friction" if viscosity_exponent is None else ""),
    ]
    if viscosity_exponent_sigma is not None:
        lines.append(f"viscosity_exponent_sigma = {viscosity_exponent_sigma:.6g}")
    if oil_nu40 is not None and oil_nu100 is not None:
        lines += ["", "[friction.oil]", f"nu40_mm2_s = {oil_nu40:.6g}", f"nu100_mm2_s = {oil_nu100:.6g}"]
    if "coolant_degC" in conditions:
        lines += ["", "[friction.film]", f"reference_coolant_degc = {float(conditions['coolant_degC']):.6g}"]
    lines += ["", "[spark]", f"retard_deg = {_toml_list(_get(sweep, 'retard_deg'))}",
              f"eta_loss = {_toml_list(np.clip(eta_loss, 0.0, 0.99))}", "",
              "[valves]", f"evo_hot_deg = {PLACEHOLDER_EVO_DEG if evo_hot_deg is None else evo_hot_deg:.6g}"
              + ("  # PLACEHOLDER: the lab's cam timing, or report --evo-reference hot" if evo_hot_deg is None else ""),
              "", "[heat]", f"ua_w_per_k = {PLACEHOLDER_UA_W_PER_K if ua_w_per_k is None else ua_w_per_k:.6g}"
              + ("  # PLACEHOLDER until postproc fit-friction" if ua_w_per_k is None else "")]
    if lockup_min_oil_degc is not None:  # the TCU's calibration: lock-up waits for warmer gearbox oil
        lines += ["", "[transmission]", f"lockup_min_oil_degc = {lockup_min_oil_degc:.6g}"]
    return "\n".join(lines) + "\n"


def convert_file(src: Path, out: Path, **options: Any) -> Path:
    """Read the lab's JSON, write the engine file, and check it with the report's own loader; ``options`` are
    the fields of ``Additions``."""
    try:
        lab = json.loads(src.read_text())
    except FileNotFoundError:
        raise BadInputError(f"lab engine file {src}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise BadInputError(f"lab engine file {src}: not readable JSON: {error}") from None
    if not isinstance(lab, dict):
        raise BadInputError(f"lab engine file {src}: not a JSON object")
    added = Additions(**options)
    text = engine_toml(lab, added, name=str(lab.get("description", src.stem))[:60])
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    except OSError as error:
        raise DiskFullError(f"cannot write {out}: {os_reason(error)}") from None
    try:
        load_engine(out)
    except BadInputError:
        out.unlink()  # a file the report would refuse is not left behind as if converted
        raise
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m postproc.lab_engine", description=__doc__.splitlines()[0])
    p.add_argument("lab_json", type=Path)
    p.add_argument("--out", type=Path, required=True)
    add_force(p, "--out")
    for flag in ("oil-nu40", "oil-nu100", "evo-hot-deg", "viscosity-exponent", "viscosity-exponent-sigma", "ua",
                 "lockup-min-oil-degc"):
        p.add_argument(f"--{flag}", type=float)
    args = p.parse_args(argv)
    try:
        refuse_existing([args.out], args.force, inputs=[args.lab_json])
        convert_file(args.lab_json, args.out, oil_nu40=args.oil_nu40, oil_nu100=args.oil_nu100,
                     evo_hot_deg=args.evo_hot_deg, viscosity_exponent=args.viscosity_exponent,
                     viscosity_exponent_sigma=args.viscosity_exponent_sigma, ua_w_per_k=args.ua,
                     lockup_min_oil_degc=args.lockup_min_oil_degc)
    except UserError as error:
        print(f"lab_engine: error: {error}", file=sys.stderr)
        return error.exit_code
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
