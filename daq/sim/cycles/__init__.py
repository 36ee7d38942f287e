"""Standard speed traces (shipped as package data) and the FTP-75 schedule built from UDDS."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

import numpy as np

from coldphase.errors import BadInputError

TRACES = ("udds", "hwfet", "us06", "wltc_3b")
FTP75_PHASE1_END_S = 505.0
FTP75_SOAK_S = 600.0


def load_trace(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(time_s, speed_mps) of a shipped trace, second by second."""
    if name not in TRACES:
        raise BadInputError(f"unknown cycle {name!r}; known: {', '.join(TRACES + ('ftp75',))}")
    text = resources.files("daq.sim.cycles").joinpath(f"{name}.csv").read_text()
    table = np.loadtxt(text.splitlines()[1:], delimiter=",")
    return table[:, 0], table[:, 1]


@dataclass(frozen=True)
class Segment:
    """One piece of a test: a driven trace from key-on to key-off, or a soak with the engine off."""

    name: str            # "phase1", "phase2", "soak", "phase3", or the trace name
    duration_s: float
    time_s: np.ndarray | None = None   # trace time from the segment start; None for a soak
    speed_mps: np.ndarray | None = None
    key_on: bool = True                # True when this segment starts with an engine start

    @property
    def driven(self) -> bool:
        return self.time_s is not None

    def distance_km(self) -> float:
        if self.time_s is None:
            return 0.0
        return float(np.trapezoid(self.speed_mps, self.time_s) / 1000.0)


def schedule(cycle: str, soak_s: float = FTP75_SOAK_S) -> list[Segment]:
    """The segments of a test: FTP-75 is phase 1 (cold), phase 2, a soak, phase 3 (hot)."""
    if cycle != "ftp75":
        t, v = load_trace(cycle)
        return [Segment(cycle, float(t[-1]), t, v)]
    t, v = load_trace("udds")
    first = t <= FTP75_PHASE1_END_S
    second = t >= FTP75_PHASE1_END_S
    return [
        Segment("phase1", FTP75_PHASE1_END_S, t[first], v[first]),
        Segment("phase2", float(t[-1] - FTP75_PHASE1_END_S), t[second] - FTP75_PHASE1_END_S, v[second],
                key_on=False),
        Segment("soak", soak_s),
        Segment("phase3", FTP75_PHASE1_END_S, t[first], v[first]),
    ]
