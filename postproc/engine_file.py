"""The engine characterization file (docs/engine-file.md): the only engine data the model may use.

A real car's post-processing has nothing but what the dyno lab measured, so every
engine quantity the models need comes from this one TOML file, checked here once so
that a bad file is one clear line for the user and not a NaN deep in a model.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from coldphase.errors import BadInputError, DataError
from coldphase.tomlfile import read_toml
from coldphase.shipped import SIM_ENGINE
from postproc import engine_defaults as defaults

DEFAULT_ENGINE = SIM_ENGINE


def _interp_clamped(x: np.ndarray, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower grid index and fraction of ``x`` on axis ``xs``, held at the ends."""
    x = np.clip(np.asarray(x, dtype=np.float64), xs[0], xs[-1])
    k = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
    return k, (x - xs[k]) / (xs[k + 1] - xs[k])


@dataclass(frozen=True)
class FuelMap:
    """Hot steady-state fuel flow over speed and brake torque, g/s, bilinear between grid points.

    Outside the grid it holds the edge value: the drive never leaves the dyno's range
    by much, and an extrapolated map would invent fuel the lab never measured.
    """

    speed_rpm: np.ndarray
    torque_nm: np.ndarray
    fuel_g_per_s: np.ndarray  # (speed, torque)

    def __call__(self, speed_rpm: np.ndarray, torque_nm: np.ndarray) -> np.ndarray:
        i, fi = _interp_clamped(speed_rpm, self.speed_rpm)
        j, fj = _interp_clamped(torque_nm, self.torque_nm)
        f = self.fuel_g_per_s
        low = f[i, j] * (1.0 - fj) + f[i, j + 1] * fj
        high = f[i + 1, j] * (1.0 - fj) + f[i + 1, j + 1] * fj
        return low * (1.0 - fi) + high * fi


@dataclass(frozen=True)
class WallNode:
    """The cylinder walls as one thermal node between the fuel's heat, the coolant and the oil,
    each rate per unit of the walls' heat capacity (postproc/models/wall_estimate.py)."""

    heat_k_per_kj: float  # K the walls gain per kJ of fuel burned
    to_coolant_per_s: float  # conductance to the coolant over the heat capacity, 1/s
    to_oil_per_s: float
    # eq. 10's own heat: walls below their hot temperature draw UA (T_hot - T_w) wholly, not the fuel's share of it
    cold_draw_per_s: float = 0.0
    hot_wall_degc: float = 0.0  # the dyno's hot wall temperature that draw is counted from


@dataclass(frozen=True, kw_only=True)
class Fuel:
    """[fuel], [fuel_map] and [full_load]: what a litre of fuel holds and what the warm engine burns."""

    lhv_j_per_kg: float
    density_kg_per_l: float
    fuel_map: FuelMap | None  # None: no [fuel_map], the analysis fits one on the hot phase (models/data_map.py)
    full_load_rpm: np.ndarray
    full_load_nm: np.ndarray

    def full_load(self, speed_rpm: np.ndarray) -> np.ndarray:
        return np.interp(speed_rpm, self.full_load_rpm, self.full_load_nm)


@dataclass(frozen=True, kw_only=True)
class Friction:
    """[friction] with [friction.oil] and [friction.film]: the hot motoring FMEP and how it grows in cold oil."""

    reference_oil_degc: float
    fmep_speed_rpm: np.ndarray
    fmep_hot_bar: np.ndarray
    viscosity_exponent: float
    viscosity_exponent_sigma: float = 0.02  # 1 sigma of i; fit-friction gives +-0.016 on the simulated dyno
    # Beyond the paper (docs/engine-file.md); the defaults are the paper's form.
    vogel_mm2_s_k_degc: tuple[float, float, float] = (0.15, 1018.74, 125.91)  # nu = A exp(B / (T + C)), eq. 3
    viscous_fraction: float = 1.0  # share of FMEP_hot that scales with viscosity
    film_coolant_weight: float = 0.0  # T_film = T_sump + w (T_coolant - T_sump) + s n/1000
    film_shear_k_per_krpm: float = 0.0
    film_reference_coolant_degc: float = 95.0
    # The dyno's (film weight, i, UA) fits its warm-up does not rule out (postproc/results/structural.py).
    dyno_alternatives: tuple[tuple[float, float, float], ...] = ()

    def film_degc(self, sump_degc: np.ndarray | float, coolant_degc: np.ndarray | float,
                  speed_rpm: np.ndarray | float) -> np.ndarray:
        """Estimated oil-film temperature: the sump lags the film in the bearings and on the liner."""
        return sump_degc + self.film_coolant_weight * (coolant_degc - sump_degc) \
            + self.film_shear_k_per_krpm * np.asarray(speed_rpm) / 1000.0

    def fmep_reference_bar(self, speed_rpm: np.ndarray) -> np.ndarray:
        """Motoring FMEP at the reference oil temperature, linear in speed between test points."""
        return np.interp(speed_rpm, self.fmep_speed_rpm, self.fmep_hot_bar)


@dataclass(frozen=True, kw_only=True)
class Spark:
    """[spark]: the efficiency a retard from MBT costs, and how far MBT moves in a cold chamber."""

    retard_deg: np.ndarray
    retard_eta_loss: np.ndarray
    mbt_cold_shift_deg_per_k: float = 0.0
    mbt_shift_warm_coolant_degc: float = 90.0

    def eta_loss(self, retard_deg: np.ndarray) -> np.ndarray:
        """d_eta_g: global efficiency lost to spark retard from MBT (paper eq. 9); none for advance."""
        return np.interp(np.maximum(retard_deg, 0.0), self.retard_deg, self.retard_eta_loss)

    def mbt_cold_shift_deg(self, coolant_degc: np.ndarray) -> np.ndarray:
        """How much earlier the true MBT is than the ECU's IgnAngleMbt in a cold engine (dyno MBT sweeps)."""
        return self.mbt_cold_shift_deg_per_k * np.maximum(self.mbt_shift_warm_coolant_degc - coolant_degc, 0.0)


@dataclass(frozen=True, kw_only=True)
class Valves:
    """[valves]: the warm engine's exhaust valve opening and the polytropic expansion before it."""

    evo_hot_deg: float  # NaN without the key: postproc/run.py takes the hot phase's
    compression_ratio: float = 10.0
    expansion_polytropic: float = 1.3


@dataclass(frozen=True, kw_only=True)
class Heat:
    """[heat] with [heat.wall]: eq. 10's conductance and the walls' thermal node."""

    ua_w_per_k: float
    ua_fuel_g_per_s: float | None = None  # the dyno's fuel flow UA was fitted at
    wall: WallNode | None = None  # [heat.wall]: the wall temperature estimate of eq. 10


@dataclass(frozen=True, kw_only=True)
class Transmission:
    """[transmission]: the TCU's own calibration, declared so that it is not an undeclared effect."""

    lockup_min_oil_degc: float | None = None  # lock-up held below this gearbox oil temperature


@dataclass(frozen=True, kw_only=True)
class Provenance:
    """What the file measured and what stands in for what it lacks (postproc/engine_defaults.py)."""

    mbt_cold_shift_measured: bool = True  # a cold MBT sweep gave the MBT shift
    expansion_measured: bool = True  # [valves] compression_ratio and expansion_polytropic given
    i_sigma_measured: bool = True  # [friction] viscosity_exponent_sigma given (a fit's), not the default
    fallbacks: tuple[str, ...] = ()  # what the file lacks and what stands in for it, one sentence each (the report)
    # scenario -> ("section.field", value)s of the spread, applied with EngineData.changed
    assumed: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()


@dataclass(frozen=True, kw_only=True)
class EngineData:
    """Everything the dyno lab handed over for one engine, a section per part of the file."""

    name: str
    displacement_m3: float
    idle_rpm: float
    path: Path
    fuel: Fuel
    friction: Friction
    spark: Spark
    valves: Valves
    heat: Heat
    transmission: Transmission = Transmission()
    provenance: Provenance = Provenance()

    def hot_map(self, user: str) -> FuelMap:
        """The [fuel_map] (or the map the analysis fitted in its place); without one ``user`` cannot run."""
        if self.fuel.fuel_map is None:
            raise DataError(f"{self.path}: {user} needs the engine file's [fuel_map] (the dyno's hot map)")
        return self.fuel.fuel_map

    def changed(self, *changes: tuple[str, Any]) -> EngineData:
        """A copy with ``("section.field", value)`` changes: a scenario of the intervals, a fitted map."""
        engine = self
        for where, value in changes:
            section, _, key = where.partition(".")
            engine = replace(engine, **{section: replace(getattr(engine, section), **{key: value})})
        return engine


def _axis(table: dict[str, Any], key: str, where: str) -> np.ndarray:
    values = _array(table, key, where)
    if values.ndim != 1 or values.size < 2 or np.any(np.diff(values) <= 0):
        raise BadInputError(f"{where}.{key} must be a strictly increasing list of at least two numbers")
    return values


def _array(table: dict[str, Any], key: str, where: str) -> np.ndarray:
    if key not in table:
        raise BadInputError(f"{where}: missing {key}")
    try:
        values = np.asarray(table[key], dtype=np.float64)
    except (TypeError, ValueError):
        raise BadInputError(f"{where}.{key} must be numbers (a ragged table?)") from None
    if not np.all(np.isfinite(values)):
        raise BadInputError(f"{where}.{key} holds a value that is not a finite number")
    return values


def _number(table: dict[str, Any], key: str, where: str, low: float, high: float) -> float:
    value = table.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInputError(f"{where}: {key} must be a number")
    if not low <= value <= high:
        raise BadInputError(f"{where}: {key} = {value:g} is outside {low:g}..{high:g}")
    return float(value)


def _section(data: dict[str, Any], name: str, path: Path) -> dict[str, Any]:
    section = data.get(name)
    if not isinstance(section, dict):
        raise BadInputError(f"{path}: missing [{name}] table (docs/engine-file.md)")
    return section


@dataclass
class _Said:
    """The fallback sentences and the assumed scenarios, in the order the sections are read (the report's)."""

    fallbacks: list[str] = field(default_factory=list)
    assumed: list[tuple[str, tuple[tuple[str, Any], ...]]] = field(default_factory=list)


def _table(data: dict[str, Any], name: str) -> dict[str, Any]:
    """An optional table: empty when absent (or not a table)."""
    value = data.get(name)
    return value if isinstance(value, dict) else {}


def load_engine(path: str | Path | None = None) -> EngineData:
    """Read and check an engine file; the simulated vehicle's own when ``path`` is None."""
    path = Path(path) if path is not None else DEFAULT_ENGINE
    data = read_toml(path, "engine file")
    engine, fuel = _section(data, "engine", path), _section(data, "fuel", path)
    friction, spark, valves = _table(data, "friction"), _table(data, "spark"), _table(data, "valves")
    heat = _section(data, "heat", path)
    said = _Said()
    # read in this order: the report lists the fallbacks as said, the intervals take the scenarios as added
    friction_data, spark_data, valves_data = _friction(friction, said), _spark(spark, said), _valves(valves, said)
    fuel_data = _fuel(data, fuel, path, said)
    return EngineData(
        name=str(engine.get("name", path.stem)),
        displacement_m3=_number(engine, "displacement_m3", "engine", 1e-5, 0.05),
        idle_rpm=_number(engine, "idle_rpm", "engine", 100, 3000),
        path=path,
        fuel=fuel_data, friction=friction_data, spark=spark_data, valves=valves_data,
        heat=_heat(heat),
        transmission=_transmission(data),
        provenance=Provenance(mbt_cold_shift_measured="mbt_cold_shift_deg_per_k" in spark,
                              expansion_measured="compression_ratio" in valves and "expansion_polytropic" in valves,
                              i_sigma_measured="viscosity_exponent_sigma" in friction,
                              fallbacks=tuple(said.fallbacks), assumed=tuple(said.assumed)),
    )


def _fuel(data: dict[str, Any], fuel: dict[str, Any], path: Path, said: _Said) -> Fuel:
    """[fuel], [fuel_map] (else fitted on the run) and [full_load] (else the hot phase's own highest torque)."""
    fuel_map = _fuel_map(data["fuel_map"], path) if "fuel_map" in data else None
    if fuel_map is None:
        said.fallbacks.append("no [fuel_map]: the hot map is fitted on the run's own warm running (Willans lines, "
                              "as --hot-map data), its slopes' 95 % band in the intervals")
    full = data.get("full_load")
    if isinstance(full, dict):
        full_rpm, full_nm = _axis(full, "speed_rpm", "full_load"), _array(full, "torque_nm", "full_load")
    else:  # only the fitted map's torque axis reads it: the hot phase's own highest torque stands in
        full_rpm, full_nm = np.array([0.0, 1.0]), np.zeros(2)
        said.fallbacks.append("no [full_load]: the fitted hot map reaches the highest torque the hot phase ran")
    if full_nm.shape != full_rpm.shape:
        raise BadInputError(f"full_load.torque_nm has {full_nm.size} values for {full_rpm.size} points")
    return Fuel(lhv_j_per_kg=_number(fuel, "lhv_mj_per_kg", "fuel", 10, 60) * 1e6,
                density_kg_per_l=_number(fuel, "density_kg_per_l", "fuel", 0.5, 1.2),
                fuel_map=fuel_map, full_load_rpm=full_rpm, full_load_nm=full_nm)


def _friction(friction: dict[str, Any], said: _Said) -> Friction:
    """[friction]: the lab's motoring FMEP and i, else the class's (postproc/engine_defaults.py), and the
    optional keys beyond the paper (absent: the paper's form)."""
    if "fmep_hot_bar" in friction or "speed_rpm" in friction:
        speed, fmep = _curve(friction, "speed_rpm", "fmep_hot_bar", "friction")
    else:
        speed, fmep = defaults.class_fmep_bar()
        said.fallbacks.append(defaults.FMEP_SENTENCE)
        said.assumed += [(f"assumed FMEP x{k:g}", (("friction.fmep_hot_bar", fmep * k),)) for k in defaults.FMEP_SPREAD]
    reference = _optional(friction, "reference_oil_degc", "friction", 20, 150, defaults.REFERENCE_OIL_DEGC)
    said.fallbacks += [] if "reference_oil_degc" in friction else [defaults.REFERENCE_OIL_SENTENCE]
    if "viscosity_exponent" in friction:
        i = _number(friction, "viscosity_exponent", "friction", 0.0, 1.0)
        sigma = _optional(friction, "viscosity_exponent_sigma", "friction", 0.0, 0.3, 0.02)
    else:
        i, sigma = defaults.VISCOSITY_EXPONENT, defaults.VISCOSITY_EXPONENT_SIGMA
        said.fallbacks.append(defaults.I_SENTENCE)
    film = _table(friction, "film")
    return Friction(
        reference_oil_degc=reference, fmep_speed_rpm=speed, fmep_hot_bar=fmep,
        viscosity_exponent=i, viscosity_exponent_sigma=sigma, vogel_mm2_s_k_degc=_vogel(friction),
        viscous_fraction=_optional(friction, "viscous_fraction", "friction", 0.0, 1.0, 1.0),
        film_coolant_weight=_optional(film, "coolant_weight", "friction.film", 0.0, 1.0, 0.0),
        film_shear_k_per_krpm=_optional(film, "shear_k_per_krpm", "friction.film", 0.0, 20.0, 0.0),
        film_reference_coolant_degc=_optional(film, "reference_coolant_degc", "friction.film", 20, 150, 95.0),
        dyno_alternatives=_dyno_alternatives(friction),
    )


def _vogel(friction: dict[str, Any]) -> tuple[float, float, float]:
    """[friction.oil]: Vogel's law from the oil's datasheet, else the paper's SAE 5W40 (eq. 3)."""
    oil = friction.get("oil")
    if not isinstance(oil, dict):
        return (0.15, 1018.74, 125.91)
    nu40 = _number(oil, "nu40_mm2_s", "friction.oil", 1.0, 1000.0)
    nu100 = _number(oil, "nu100_mm2_s", "friction.oil", 0.5, nu40)
    if nu100 >= nu40:
        raise BadInputError("friction.oil: nu100_mm2_s must be below nu40_mm2_s (oil thins when hot)")
    return vogel_from_datasheet(nu40, nu100, _optional(oil, "vogel_c_degc", "friction.oil", 20.0, 400.0, 125.91))


def _dyno_alternatives(friction: dict[str, Any]) -> tuple[tuple[float, float, float], ...]:
    """[[friction.dyno_alternatives]]: what the lab's warm-up cannot pin down (postproc/fits/dyno_ridge.py)."""
    alts = friction.get("dyno_alternatives", [])
    if not isinstance(alts, list) or not all(isinstance(a, dict) for a in alts):
        raise BadInputError("friction.dyno_alternatives must be [[friction.dyno_alternatives]] tables")
    return tuple((_number(a, "film_coolant_weight", "friction.dyno_alternatives", 0.0, 1.0),
                  _number(a, "viscosity_exponent", "friction.dyno_alternatives", 0.0, 1.0),
                  _number(a, "ua_w_per_k", "friction.dyno_alternatives", 0.0, 10_000)) for a in alts)


def _spark(spark: dict[str, Any], said: _Said) -> Spark:
    """[spark]: the lab's retard sweep, else the class's curve, and the cold MBT shift (absent: none)."""
    if "retard_deg" in spark or "eta_loss" in spark:
        retard, loss = _curve(spark, "retard_deg", "eta_loss", "spark")
        if np.any(loss < 0) or np.any(loss >= 1):
            raise BadInputError("spark.eta_loss must be fractions in 0..1")
    else:
        retard, loss = defaults.class_spark_loss()
        said.fallbacks.append(defaults.SPARK_SENTENCE)
        said.assumed += [(f"assumed spark loss x{k:g}", (("spark.retard_eta_loss", loss * k),))
                         for k in defaults.SPARK_SPREAD]
    return Spark(retard_deg=retard, retard_eta_loss=loss,
                 mbt_cold_shift_deg_per_k=_optional(spark, "mbt_cold_shift_deg_per_k", "spark", 0.0, 1.0, 0.0),
                 mbt_shift_warm_coolant_degc=_optional(spark, "mbt_shift_warm_coolant_degc", "spark", 20, 150, 90.0))


def _valves(valves: dict[str, Any], said: _Said) -> Valves:
    """[valves]: the hot EVO (else the hot phase's own, postproc/run.py) and the expansion's polytrope."""
    if "evo_hot_deg" in valves:
        evo = _number(valves, "evo_hot_deg", "valves", -180, 180)
    else:
        evo = float("nan")
        said.fallbacks.append(defaults.EVO_SENTENCE)
    return Valves(evo_hot_deg=evo,
                  compression_ratio=_optional(valves, "compression_ratio", "valves", 4.0, 25.0, 10.0),
                  expansion_polytropic=_optional(valves, "expansion_polytropic", "valves", 1.05, 1.45, 1.3))


def _heat(heat: dict[str, Any]) -> Heat:
    """[heat]: eq. 10's UA, the dyno's fuel flow it was fitted at, and [heat.wall]."""
    return Heat(ua_w_per_k=_number(heat, "ua_w_per_k", "heat", 0, 10_000),
                ua_fuel_g_per_s=_number(heat, "ua_fuel_g_per_s", "heat", 1e-3, 100.0) if "ua_fuel_g_per_s" in heat
                else None,
                wall=_wall_node(heat))


def _transmission(data: dict[str, Any]) -> Transmission:
    """[transmission] lockup_min_oil_degc: a calibration rule of the TCU, declared, so not an undeclared effect."""
    transmission = _table(data, "transmission")
    if "lockup_min_oil_degc" not in transmission:
        return Transmission()
    return Transmission(lockup_min_oil_degc=_number(transmission, "lockup_min_oil_degc", "transmission", -40.0, 150.0))


def _wall_node(heat: dict[str, Any]) -> WallNode | None:
    wall = heat.get("wall")
    if not isinstance(wall, dict):
        return None
    return WallNode(_number(wall, "heat_k_per_kj", "heat.wall", 0.0, 1.0),
                    _number(wall, "to_coolant_per_s", "heat.wall", 0.0, 1.0),
                    _number(wall, "to_oil_per_s", "heat.wall", 0.0, 1.0),
                    _optional(wall, "cold_draw_per_s", "heat.wall", 0.0, 1.0, 0.0),
                    _optional(wall, "hot_wall_degc", "heat.wall", 20.0, 200.0, 0.0))


def _curve(table: dict[str, Any], x_key: str, y_key: str, where: str) -> tuple[np.ndarray, np.ndarray]:
    x, y = _axis(table, x_key, where), _array(table, y_key, where)
    if y.shape != x.shape:
        raise BadInputError(f"{where}.{y_key} has {y.size} values for {x.size} points")
    return x, y


def _fuel_map(fmap: Any, path: Path) -> FuelMap:
    """[fuel_map]: fuel flow on a speed x torque grid, checked."""
    if not isinstance(fmap, dict):
        raise BadInputError(f"{path}: [fuel_map] must be a table (docs/engine-file.md)")
    speed, torque = _axis(fmap, "speed_rpm", "fuel_map"), _axis(fmap, "torque_nm", "fuel_map")
    table = _array(fmap, "fuel_g_per_s", "fuel_map")
    if table.shape != (speed.size, torque.size):
        raise BadInputError(f"fuel_map.fuel_g_per_s is {'x'.join(map(str, table.shape))}, "
                            f"expected {speed.size}x{torque.size} (speed rows, torque columns)")
    if np.any(table < 0):
        raise BadInputError("fuel_map.fuel_g_per_s holds a negative fuel flow")
    return FuelMap(speed, torque, table)


def _optional(table: dict[str, Any], key: str, where: str, low: float, high: float, default: float) -> float:
    return default if key not in table else _number(table, key, where, low, high)


def vogel_from_datasheet(nu40_mm2_s: float, nu100_mm2_s: float, c_degc: float) -> tuple[float, float, float]:
    """Vogel A, B from the datasheet's kinematic viscosity at 40 and 100 degC, with C given:
    B = ln(nu40 / nu100) / (1/(40 + C) - 1/(100 + C)), A = nu40 exp(-B / (40 + C))."""
    b = np.log(nu40_mm2_s / nu100_mm2_s) / (1.0 / (40.0 + c_degc) - 1.0 / (100.0 + c_degc))
    return float(nu40_mm2_s * np.exp(-b / (40.0 + c_degc))), float(b), float(c_degc)
