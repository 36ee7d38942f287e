"""What an export hands on: decoded blocks of one source, the sources a first pass found, the run's facts.

Below the readers (``run_stream``, ``can_decode``) and the writers (MF4, Foxglove, tables, the live
view), so the CAN decoder builds blocks without importing the stream that calls it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from coldphase import dbcs
from daq.export.coverage import Coverage

TEXT_SUFFIX = "_text"


@dataclass
class Block:
    """Samples of one source: a CAN message (``/vehicle/NAME``) or an ECU raster (``/ecu/10ms``)."""

    kind: str  # "vehicle" (a DBC message) or "ecu" (an XCP raster)
    source: str  # "EMS_1", "10ms"
    names: list[str]
    units: list[str]
    time_ns: np.ndarray  # int64, vehicle time (Unix epoch ns)
    values: np.ndarray  # float64 (samples, names)
    exact: dict[str, np.ndarray] = field(default_factory=dict)  # ECU integer columns in their own type
    # A value-to-text channel's text per sample (an MF4 from CANape or INCA: gear "P", "R", "N", "D"), beside its
    # number in ``values`` (the raw code, or NaN where a table with a numeric default gives a text).
    texts: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.time_ns.shape[0])

    @property
    def topic(self) -> str:
        return f"/{self.kind}/{self.source}"


def text_name(name: str) -> str:
    """The exported column, field or channel that carries a text channel's texts beside its number."""
    return f"{name}{TEXT_SUFFIX}"


@dataclass
class Source:
    """What the first pass found about one source: its signal names and units, and its sample count."""

    kind: str
    source: str
    names: list[str]
    units: list[str]
    comments: list[str] = field(default_factory=list)
    samples: int = 0


@dataclass
class RunInfo:
    """Everything but the samples: found by the first pass, needed before the first block is written."""

    path: Path
    origin_ns: int  # earliest frame or sample: time zero of --start/--end
    time_scale: float
    dbc: dbcs.Databases  # the run's own DBC, or the user's --dbc
    sources: dict[str, Source]  # topic -> source, in the DBC's and the file's order
    attachments: dict[str, bytes]
    recorder: dict[str, Any]
    events: list[dict[str, Any]]
    notes: list[str]
    coverage: Coverage = field(default_factory=Coverage)  # what the databases decode of the frames, and why not

    def stretch(self, stamps: np.ndarray) -> np.ndarray:
        """Recorder time -> vehicle time (t0 + (t - t0) * N), as postproc does for a source run N x real time."""
        if self.time_scale == 1.0:
            return stamps.astype(np.int64)
        shifted = (stamps - self.origin_ns).astype(np.float64) * self.time_scale
        return self.origin_ns + np.rint(shifted).astype(np.int64)

    def unstretch(self, seconds: float) -> int:
        return self.origin_ns + int(round(seconds * 1e9))
