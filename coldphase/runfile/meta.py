"""What a run file says about itself that every reader of its contents needs: the recorder's time
scale (a simulated source run N times faster than real time) and the DBC its frames decode with."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from cantools.database.can import Database

from coldphase.codec import load_dbc
from coldphase.errors import BadInputError
from coldphase.runfile.base import DBC_NAME


def time_scale(recorder: dict[str, Any], path: Path) -> float:
    """The recorder's ``time_scale``: source seconds per vehicle second (1 for a real car)."""
    raw = recorder.get("time_scale", 1)
    try:
        scale = float(raw)
    except (TypeError, ValueError):
        raise BadInputError(f"{path}: recorder time_scale {raw!r} is not a number") from None
    if not np.isfinite(scale) or scale <= 0:
        raise BadInputError(f"{path}: recorder time_scale {raw!r} must be a positive number")
    return scale


def run_dbc(attachments: dict[str, bytes], notes: list[str], frames: int) -> Database:
    """The run's own DBC, else the project's; a file of physical channels only (INCA) needs none."""
    if DBC_NAME in attachments:
        try:
            return load_dbc(text=attachments[DBC_NAME].decode())
        except (UnicodeDecodeError, BadInputError) as error:
            notes.append(f"the embedded DBC is unusable ({error}); used the project's dbc/vehicle.dbc")
    elif frames:
        notes.append("no DBC embedded in the run file; used the project's dbc/vehicle.dbc")
    return load_dbc()
