"""Find the cold test and its hot repeat in a recording: FTP-75 phase 1 and phase 3, a WLTC and the next one.

Both drive the same trace (the cycle's analysed phases, ``coldphase.cycles``), so each is where
the measured vehicle speed matches it best (normalised cross-correlation over every lag, by
FFT); the first match is the cold start, the last, after the engine-off soak, the hot start.
The cycle's phases follow from that start by their offsets in the definition. How closely the
driver followed the trace is reported with the FTP's own tolerance (2 mph and 1 s either side).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict

import numpy as np
import pandas as pd

from coldphase.errors import DataError
from postproc import names
from postproc.pipeline.types import GAP_S, Phase, Series
from postproc.schedule import KMH_PER_MPS, Cycle

MIN_CORRELATION = 0.9
TOLERANCE_KMH = 3.2187  # 2 mph
TOLERANCE_S = 1.0
RUNNING_FRACTION = 0.5
KEY_ON_SNAP_S = 3.0


def normalised_xcorr(signal: np.ndarray, template: np.ndarray) -> np.ndarray:
    """Pearson correlation of ``template`` with every window of ``signal`` (one value per lag), via FFT."""
    n, m = signal.size, template.size
    if n < m:
        return np.empty(0)
    size = 1 << int(np.ceil(np.log2(n + m)))
    t = template - template.mean()
    products = np.fft.irfft(np.fft.rfft(signal, size) * np.conj(np.fft.rfft(t, size)), size)[: n - m + 1]
    s1 = np.concatenate([[0.0], np.cumsum(signal)])
    s2 = np.concatenate([[0.0], np.cumsum(signal * signal)])
    window_sum = s1[m:] - s1[:-m]
    window_var = np.maximum(s2[m:] - s2[:-m] - window_sum ** 2 / m, 0.0)
    scale = np.sqrt(window_var * np.sum(t * t))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(scale > 1e-9 * max(float(scale.max(initial=0.0)), 1.0), products / scale, 0.0)
    return rho


def _matches(rho: np.ndarray, window: int) -> list[int]:
    """Lags of the separate good matches, in time order (non-maximum suppression over one phase)."""
    rho = rho.copy()
    found = []
    while rho.size and rho.max() >= MIN_CORRELATION:
        best = int(np.argmax(rho))
        found.append(best)
        rho[max(0, best - window):best + window] = -1.0
    return sorted(found)


def _outside_tolerance_s(speed_kmh: np.ndarray, schedule_kmh: np.ndarray, dt_s: float) -> float:
    """Seconds the speed left the band: schedule's max/min within +-1 s, +-2 mph."""
    half = int(round(TOLERANCE_S / dt_s))
    padded = np.pad(schedule_kmh, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    upper, lower = windows.max(axis=1) + TOLERANCE_KMH, windows.min(axis=1) - TOLERANCE_KMH
    return float(np.count_nonzero((speed_kmh > upper) | (speed_kmh < lower)) * dt_s)


def _key_on(running: np.ndarray, start_row: int, dt_s: float) -> tuple[float | None, float | None]:
    """The engine start at or before ``start_row`` and how long the engine was off before it."""
    off = np.flatnonzero(~running[: start_row + 1])
    if off.size == 0:
        return None, None
    last_off = int(off[-1])
    key_on_row = last_off + 1
    earlier_on = np.flatnonzero(running[:last_off + 1])
    off_since = int(earlier_on[-1]) + 1 if earlier_on.size else None
    off_for = (key_on_row - off_since) * dt_s if off_since is not None else None
    return key_on_row * dt_s, off_for


def engine_starts_s(running: Series) -> np.ndarray:
    """Exact times of engine starts: the first 'running' sample after a stop or a silence (key-off)."""
    on = running.values > RUNNING_FRACTION
    t = running.time_s
    previous_off = np.concatenate([[True], ~on[:-1] | (np.diff(t) > GAP_S)])
    return t[on & previous_off]


def _start_s(lag: int, starts_s: np.ndarray, dt_s: float) -> float:
    """The bag starts at engine start: one within KEY_ON_SNAP_S of the best lag is the phase's start
    (the trace opens with idle, so the correlation alone is loose by a bin or two)."""
    lag_s = lag * dt_s
    near = starts_s[np.abs(starts_s - lag_s) <= KEY_ON_SNAP_S]
    return float(near[np.argmin(np.abs(near - lag_s))]) if near.size else lag_s


@dataclass(frozen=True)
class _Search:
    """One file's whole-run table searched for the cycle's trace."""

    table: pd.DataFrame
    source: Path
    dt_s: float
    starts_s: np.ndarray  # the file's exact engine starts
    cycle: Cycle
    lags: list[int]  # where the trace is driven
    rho: np.ndarray  # the correlation at every lag
    template: np.ndarray  # the trace at dt_s
    running: np.ndarray  # engine-on rows


def _phase(search: _Search, role: str, lag: int) -> Phase:
    rows, dt_s, starts_s = search.template.size, search.dt_s, search.starts_s
    start_s = _start_s(lag, starts_s, dt_s)
    first = int(round(start_s / dt_s))
    speed = search.table[names.VEHICLE_SPEED].to_numpy()[first:first + rows]
    key_on, off_for = _key_on(search.running, first, dt_s)
    if key_on is not None and starts_s.size:
        key_on = float(starts_s[np.argmin(np.abs(starts_s - key_on))])
    return Phase(role, search.source, start_s, rows, dt_s, **following(speed, dt_s, search.cycle),
                 correlation=float(search.rho[lag]), key_on_s=key_on, engine_off_before_s=off_for)


class Following(TypedDict):
    """How closely a phase followed the trace (``Phase``'s fields of the same names)."""

    distance_km: float
    rms_error_kmh: float
    outside_tolerance_s: float


def following(speed_kmh: np.ndarray, dt_s: float, cycle: Cycle) -> Following:
    """How closely a phase's speed (on bins of ``dt_s`` from its start) follows the cycle's trace."""
    template = cycle.speed_kmh(dt_s)
    speed = np.nan_to_num(np.pad(speed_kmh[:template.size], (0, max(template.size - speed_kmh.size, 0))))
    return Following(distance_km=float(speed.sum() * dt_s / KMH_PER_MPS / 1000.0),
                     rms_error_kmh=float(np.sqrt(np.mean((speed - template) ** 2))),
                     outside_tolerance_s=_outside_tolerance_s(speed, template, dt_s))


def _search(table: pd.DataFrame, source: Path, dt_s: float, starts_s: np.ndarray, cycle: Cycle) -> _Search:
    """Lags of the trace drives, the correlation at every lag, the schedule at dt_s, engine-on rows."""
    if names.VEHICLE_SPEED not in table:
        raise DataError(f"{source}: no vehicle speed ({names.VEHICLE_SPEED}) in the run: cannot find the phases")
    template = cycle.speed_kmh(dt_s)
    speed = np.nan_to_num(table[names.VEHICLE_SPEED].to_numpy())
    rho = normalised_xcorr(speed, template)
    running = np.nan_to_num(table.get(names.ENGINE_RUNNING, pd.Series(np.ones(len(table)))).to_numpy())
    return _Search(table, source, dt_s, starts_s, cycle, _matches(rho, template.size), rho, template,
                   running > RUNNING_FRACTION)


def trace_name(cycle: Cycle) -> str:
    """How errors name the trace searched for: FTP-75's phase 1/3, or the cycle's analysed phases."""
    if cycle.name == "ftp75":
        return "the FTP-75 phase 1/3 trace"
    return f"the {cycle.label} trace ({', '.join(p.label for p in cycle.analysed)}; {cycle.analysed_s:g} s)"


def find_phases(table: pd.DataFrame, source: Path, dt_s: float, starts_s: np.ndarray,
                cycle: Cycle) -> tuple[Phase, Phase]:
    """The cold test and its hot repeat in one recording (``starts_s``: its exact engine starts)."""
    search = _search(table, source, dt_s, starts_s, cycle)
    if len(search.lags) < 2:
        raise DataError(f"{source}: found {len(search.lags)} drive(s) of {trace_name(cycle)} (correlation >= "
                        f"{MIN_CORRELATION}), need the cold and the hot one; give the hot test's file with --hot")
    return _phase(search, "cold", search.lags[0]), _phase(search, "hot", search.lags[-1])


def find_phase(table: pd.DataFrame, source: Path, dt_s: float, starts_s: np.ndarray, role: str,
               cycle: Cycle) -> Phase:
    """One test in a file of its own: the first trace drive for the cold, the last for the hot."""
    search = _search(table, source, dt_s, starts_s, cycle)
    if not search.lags:
        raise DataError(f"{source}: no drive of {trace_name(cycle)} found (best correlation "
                        f"{float(search.rho.max(initial=0.0)):.2f} < {MIN_CORRELATION})")
    return _phase(search, role, search.lags[0] if role == "cold" else search.lags[-1])
