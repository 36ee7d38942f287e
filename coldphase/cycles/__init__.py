"""Driving cycles from a definition: a speed trace and its named phases, shipped or from a user's CSV.

Both sides read the same definition: the simulator drives it (``daq simulate --cycle``), the
post-processor finds its phases in a recording and splits the results by them. A phase is
*analysed* when the cold test and its hot repeat both drive it: FTP-75's phase 1 (its hot
repeat is the test's phase 3; phase 2 is driven once, between them), every phase of the WLTC.
The traces are the standards' published second-by-second schedules (README.md beside them).

A user's cycle is a CSV with a header: ``time_s``, one of ``speed_kmh`` / ``speed_mps`` /
``speed_mph``, and optionally ``phase`` (each row's phase name; consecutive rows of one name are
one phase). Without a ``phase`` column the whole trace is one phase.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from coldphase.errors import BadInputError

KMH_PER_MPS = 3.6
SPEED_COLUMNS = {"speed_mps": 1.0, "speed_kmh": 1.0 / KMH_PER_MPS, "speed_mph": 0.44704}
TRACES = ("udds", "hwfet", "us06", "wltc_3b")  # the shipped trace files
FTP75 = "ftp75"


@dataclass(frozen=True)
class CyclePhase:
    name: str  # also the bag's key stem: ``<name>_fuel_g``
    label: str  # what tables call it
    start_s: float
    end_s: float
    analysed: bool = True  # the hot repeat drives it again
    hot_name: str = ""  # its hot repeat's name (``hot_<name>``; FTP-75: phase3)

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def repeat_name(self) -> str:
        return self.hot_name or f"hot_{self.name}"


@dataclass(frozen=True)
class Cycle:
    """A speed trace (from 0 s) and its phases, contiguous from 0 to its end."""

    name: str
    label: str
    time_s: np.ndarray
    speed_mps: np.ndarray
    phases: tuple[CyclePhase, ...]
    always_hot_repeat: bool = False  # FTP-75: phase 3 is part of the test

    @property
    def analysed(self) -> tuple[CyclePhase, ...]:
        return tuple(p for p in self.phases if p.analysed)

    @property
    def analysed_s(self) -> float:
        """The span the cold test and its hot repeat both drive, from 0 s."""
        return self.analysed[-1].end_s

    def speed_kmh(self, dt_s: float) -> np.ndarray:
        """The analysed trace on the bins [k dt, (k+1) dt), at each bin's centre, km/h."""
        centres = (np.arange(int(round(self.analysed_s / dt_s))) + 0.5) * dt_s
        return np.interp(centres, self.time_s, self.speed_mps) * KMH_PER_MPS

    def phase_rows(self, dt_s: float) -> list[tuple[CyclePhase, int, int]]:
        """Each analysed phase with its first row and its end row (exclusive) on bins of ``dt_s``."""
        return [(p, int(round(p.start_s / dt_s)), int(round(p.end_s / dt_s))) for p in self.analysed]

    def distance_km(self, start_s: float = 0.0, end_s: float | None = None) -> float:
        """The trace's distance over [start_s, end_s] (default: the analysed span)."""
        end_s = self.analysed_s if end_s is None else end_s
        keep = (self.time_s >= start_s) & (self.time_s <= end_s)
        return float(np.trapezoid(self.speed_mps[keep], self.time_s[keep]) / 1000.0)

    def piece(self, phase: CyclePhase) -> tuple[np.ndarray, np.ndarray]:
        """(time from the phase's start, speed m/s) of one phase, its end points included."""
        keep = (self.time_s >= phase.start_s) & (self.time_s <= phase.end_s)
        return self.time_s[keep] - phase.start_s, self.speed_mps[keep]


def _read_trace(name: str) -> tuple[np.ndarray, np.ndarray]:
    text = resources.files("coldphase.cycles").joinpath(f"{name}.csv").read_text()
    table = np.loadtxt(text.splitlines()[1:], delimiter=",")
    return table[:, 0], table[:, 1]


def _ftp75() -> Cycle:
    t, v = _read_trace("udds")
    return Cycle(FTP75, "FTP-75", t, v, (CyclePhase("phase1", "phase 1", 0.0, 505.0, True, "phase3"),
                                         CyclePhase("phase2", "phase 2", 505.0, float(t[-1]), False)),
                 always_hot_repeat=True)


WLTC_3B_PHASES = (("low", "low", 0.0, 589.0), ("medium", "medium", 589.0, 1022.0),
                  ("high", "high", 1022.0, 1477.0), ("extra_high", "extra high", 1477.0, 1800.0))
LABELS = {"udds": "UDDS", "hwfet": "HWFET", "us06": "US06", "wltc_3b": "WLTC class 3b"}


def shipped(name: str) -> Cycle:
    """A shipped cycle by name (``ftp75`` or a trace's name)."""
    if name == FTP75:
        return _ftp75()
    if name not in TRACES:
        raise BadInputError(f"unknown cycle {name!r}; known: {', '.join((FTP75,) + TRACES)}, or a CSV with "
                            "--cycle-file")
    t, v = _read_trace(name)
    if name == "wltc_3b":
        phases = tuple(CyclePhase(*p) for p in WLTC_3B_PHASES)
    else:
        phases = (CyclePhase(name, LABELS[name], 0.0, float(t[-1])),)
    return Cycle(name, LABELS[name], t, v, phases)


def _key(text: str) -> str:
    return re.sub(r"[^a-z0-9]", "", text.lower())


def named(text: str) -> Cycle | None:
    """The shipped cycle a test sheet's ``[test] cycle`` names ("FTP-75", "WLTC class 3b", "wltc_3b"), or None."""
    wanted = _key(text)
    for name in (FTP75, *TRACES):
        if wanted in (_key(name), _key(LABELS.get(name, "FTP-75" if name == FTP75 else name))):
            return shipped(name)
    return None


def _column(rows: list[dict[str, str]], name: str, where: str) -> np.ndarray:
    try:
        values = np.array([float(row[name]) for row in rows])
    except (TypeError, ValueError):
        raise BadInputError(f"{where}: column {name} holds a value that is not a number") from None
    if not np.all(np.isfinite(values)):
        raise BadInputError(f"{where}: column {name} holds a value that is not finite")
    return values


def _phases_of(rows: list[dict[str, str]], t: np.ndarray, where: str) -> tuple[CyclePhase, ...]:
    labels = [(row.get("phase") or "").strip() for row in rows]
    if not any(labels):
        return (CyclePhase("whole", "whole cycle", 0.0, float(t[-1])),)
    if not all(labels):
        raise BadInputError(f"{where}: the phase column is empty on some rows (name every row's phase)")
    edges = [0] + [k for k in range(1, len(labels)) if labels[k] != labels[k - 1]] + [len(labels) - 1]
    spans = [(labels[a], float(t[a]), float(t[b])) for a, b in zip(edges, edges[1:])]
    names = [_slug(label) for label, _, _ in spans]
    if len(set(names)) != len(names):
        raise BadInputError(f"{where}: phase names must each come once, in one run of rows ({', '.join(names)})")
    return tuple(CyclePhase(name, label, a, b) for name, (label, a, b) in zip(names, spans))


def _slug(label: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_") or "phase"


def from_csv(path: str | Path) -> Cycle:
    """A user's cycle (module docstring); a malformed file is one ``BadInputError`` line."""
    path = Path(path)
    try:
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            rows = list(reader)
            header = [h.strip() for h in reader.fieldnames or []]
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise BadInputError(f"cannot read the cycle file {path}: {error}") from None
    rows = [{(k or "").strip(): v for k, v in row.items()} for row in rows]
    unit = next((c for c in SPEED_COLUMNS if c in header), None)
    if "time_s" not in header or unit is None:
        raise BadInputError(f"{path}: a cycle CSV needs a header with time_s and one of {', '.join(SPEED_COLUMNS)}")
    if len(rows) < 10:
        raise BadInputError(f"{path}: a cycle needs at least 10 rows of its trace, found {len(rows)}")
    t, v = _column(rows, "time_s", str(path)), _column(rows, unit, str(path)) * SPEED_COLUMNS[unit]
    if t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise BadInputError(f"{path}: time_s must start at 0 and rise on every row")
    if np.any(v < 0):
        raise BadInputError(f"{path}: a speed is negative")
    return Cycle(_slug(path.stem), path.stem, t, v, _phases_of(rows, t, str(path)))
