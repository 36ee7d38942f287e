"""fit-friction's readings written into a copy of the engine file it fitted with (``--write-engine``).

A lab used to paste i, its sigma, UA, the dyno's fuel flow and the warm-up's ridge readings into
the engine file by hand, and a file without them silently loses the heat-flow scaling and the
intervals' ridge scenarios. Here every reading the fit has goes in, each with a comment saying
where it came from. tomlkit edits the TOML in place, so the source file's other values, its
comments and its layout stay as they were (tomllib only reads).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import tomlkit
from tomlkit.items import Table

from coldphase.errors import DiskFullError, os_reason
from postproc.engine_file import DEFAULT_ENGINE, load_engine

# A sigma of i under this is written as it: the sigma is a width of the report's intervals, and a
# degenerate fit's zero would claim i exact.
SIGMA_FLOOR = 1e-4
WALL_KEYS = ("heat_k_per_kj", "to_coolant_per_s", "to_oil_per_s", "cold_draw_per_s", "hot_wall_degc")
ALTERNATIVE_KEYS = ("film_coolant_weight", "viscosity_exponent", "ua_w_per_k", "rms_mg_s")


def _g(value: float) -> float:
    """Six significant digits, as postproc/lab_engine.py writes every number."""
    return float(f"{float(value):.6g}")


def _value(number: float, comment: str) -> Any:
    item = tomlkit.item(_g(number))
    item.comment(comment)
    return item


def _table(doc: Any, name: str) -> Table:
    if name not in doc:
        doc[name] = tomlkit.table()
    return doc[name]


def _bound_mark(fit: dict, key: str) -> str:
    side = fit.get("at_bound", {}).get(key)
    asked = fit["unbounded_exponent"] if key == "viscosity_exponent" else fit["unbounded_ua_w_per_k"]
    return f"; AT ITS {side.upper()} BOUND (the data ask for {asked:.4g}): a diagnosis, not a result" if side else ""


def _friction(doc: Any, fit: dict, origin: str) -> None:
    friction = _table(doc, "friction")
    friction["viscosity_exponent"] = _value(
        fit["viscosity_exponent"], f"{origin}: i jointly with UA, walls {fit['wall_channel']}"
        + _bound_mark(fit, "viscosity_exponent"))
    friction["viscosity_exponent_sigma"] = _value(
        max(fit["viscosity_exponent_sigma"], SIGMA_FLOOR),
        f"{origin}: 1 sigma of i (statistics {fit['viscosity_exponent_sigma_statistical']:.2g}, "
        f"early / late half {fit['half_exponents'][0]:.3f} / {fit['half_exponents'][1]:.3f})")
    if "dyno_alternatives" in friction:  # an earlier fit's ridge belongs to that fit's i and UA
        del friction["dyno_alternatives"]
    if not fit.get("alternatives"):
        return
    ridge = tomlkit.aot()
    for alt in fit["alternatives"]:
        table = tomlkit.table()
        table.comment(f"{origin}: not ruled out by the warm-up (RMS {alt['rms_mg_s']:.3f} mg/s, "
                      f"the best fit's {fit['rms_residual_g_s'] * 1e3:.3f})")
        for key in ALTERNATIVE_KEYS:
            table.add(key, _g(alt[key]))
        ridge.append(table)
    ridge[-1].add(tomlkit.nl())  # a blank line before the next table, as in the rest of the file
    friction["dyno_alternatives"] = ridge


def _heat(doc: Any, fit: dict, origin: str) -> None:
    heat = _table(doc, "heat")
    heat["ua_w_per_k"] = _value(fit["ua_w_per_k"], f"{origin}: UA {fit['ua_w_per_k']:.4g} +- "
                                f"{fit['ua_sigma_w_per_k']:.2g} W/K jointly with i" + _bound_mark(fit, "ua_w_per_k"))
    if fit.get("hot_fuel_g_s") is not None:
        at = f"{fit['speed_rpm']:.0f} rpm / {fit['torque_nm']:.0f} Nm"
        heat["ua_fuel_g_per_s"] = _value(fit["hot_fuel_g_s"], f"{origin}: the dyno's fuel flow at the hot end, "
                                         f"where UA was fitted ({at})")
    node = fit.get("wall_node")
    if node is not None:
        wall = tomlkit.table()
        wall.comment(f"{origin}: the wall node, following {fit['wall_channel']} within "
                     f"{fit['wall_node_rms_k']:.2f} K rms")
        for key in WALL_KEYS:
            wall.add(key, _g(node[key]))
        heat["wall"] = wall


def write_engine(source: Path | None, fit: dict, out: Path) -> Path:
    """``source`` (the engine file the fit ran with; None: the simulated vehicle's) with the fit's readings
    (``FrictionFit.as_dict()``, the numbers of its --json) written to ``out``, then checked with the report's
    own loader."""
    source = source or DEFAULT_ENGINE
    doc = tomlkit.parse(source.read_text())
    origin = f"postproc fit-friction {Path(fit['source']).name}"
    _friction(doc, fit, origin)
    _heat(doc, fit, origin)
    text = f"# {origin} wrote its readings into {source.name} (the comments say which)\n" + tomlkit.dumps(doc)
    partial = out.with_name(out.name + ".partial")
    try:
        partial.write_text(text)
        os.replace(partial, out)
    except OSError as error:
        raise DiskFullError(f"cannot write {out}: {os_reason(error)}") from None
    load_engine(out)
    return out
