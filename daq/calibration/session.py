"""What ``daq calibrate`` does on a connected ECU: plan writes, apply them, show, save, snapshot.

Planning converts every value to the ECU's bytes before anything is sent, so a value outside
the A2L's limits (or a name the A2L lacks) stops the command with nothing written.
"""

from __future__ import annotations

import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l import A2lDatabase
from daq.a2l_cal import A2lCharacteristic, characteristic, characteristic_names
from daq.calibration.params import Parameter, read_file, write_file

SHAPES = {"VALUE": "value", "VAL_BLK": "block", "CURVE": "curve", "MAP": "map"}


def planned_writes(a2l: A2lDatabase, path: Path | None,
                   assignments: list[tuple[str, float]]) -> list[tuple[A2lCharacteristic, np.ndarray]]:
    """(characteristic, physical value) for every write asked for, each already checked against the A2L."""
    wanted: dict[str, Any] = {}
    for p in read_file(path) if path is not None else []:
        if p.text is not None:
            raise BadInputError(f"{path}: {p.name} is given as text ({p.text!r}); give its number")
        wanted[p.name] = p.values
    wanted.update({name: np.array(value) for name, value in assignments})
    plan = []
    for name, value in wanted.items():
        c = characteristic(a2l, name)
        c.to_raw(value)  # raises the one-line refusal outside the limits
        plan.append((c, value))
    return plan


def formatted(c: A2lCharacteristic, value: np.ndarray) -> str:
    flat = [f"{v:.7g}" for v in np.atleast_1d(value).ravel()]
    text = flat[0] if c.kind == "VALUE" else "[" + ", ".join(flat) + "]"
    return f"{c.name} = {text} {c.unit}".rstrip()


def apply(client: Any, plan: list[tuple[A2lCharacteristic, np.ndarray]]) -> None:
    for c, value in plan:
        back = client.write(c, value)
        print(f"wrote {formatted(c, back)} (read back)", file=sys.stderr)


def show(client: Any, names: list[str]) -> None:
    if names == ["all"]:
        names = characteristic_names(client.a2l)
    for name in names:
        c = client.characteristic(name)
        print(formatted(c, client.read(c)))


def _rounded(c: A2lCharacteristic, value: np.ndarray) -> np.ndarray:
    """A FLOAT32 as the shortest decimal that is the same float32 (0.8, not 0.800000011920929)."""
    if c.dtype.itemsize == 4 and c.dtype.kind == "f":
        return np.vectorize(lambda v: float(str(np.float32(v))))(value).astype(np.float64)
    return np.asarray(value, dtype=np.float64)


def read_all(client: Any) -> list[tuple[A2lCharacteristic, np.ndarray]]:
    """Every CHARACTERISTIC the ECU holds, physical, in A2L order."""
    out = []
    for name in characteristic_names(client.a2l):
        c = characteristic(client.a2l, name)
        out.append((c, _rounded(c, client.read(c))))
    return out


def save(client: Any, path: Path, where: str) -> None:
    parameters = [Parameter(c.name, SHAPES[c.kind], value, unit=c.unit) for c, value in read_all(client)]
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    write_file(path, parameters, f"daq calibrate --save: {client.a2l.path.name} over XCP {where}, {stamp}")
    print(f"saved {len(parameters)} parameters to {path}", file=sys.stderr)
