"""The parameters in force when a recording starts: an UPLOAD of each CHARACTERISTIC named, stored in
the run file as one ``calibration`` event (JSON: name -> value, unit, and the pages in use)."""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from coldphase.errors import DeviceError
from coldphase.records import RecorderEvent
from daq.a2l import A2lDatabase
from daq.a2l_cal import A2lCharacteristic, characteristic, characteristic_names

CALIBRATION_EVENT = "calibration"


def snapshot_characteristics(a2l: A2lDatabase, names: list[str]) -> list[A2lCharacteristic]:
    """``["all"]`` is every CHARACTERISTIC; unknown names are refused before recording starts. Resolved
    here, in the thread that opened the A2L (pya2l's database belongs to it)."""
    if names == ["all"]:
        names = characteristic_names(a2l)
    return [characteristic(a2l, name) for name in names]


def snapshot_event(master: Any, characteristics: list[A2lCharacteristic]) -> RecorderEvent:
    values: dict[str, Any] = {}
    for c in characteristics:
        name = c.name
        try:
            master.setMta(c.address, c.extension)
            physical = c.to_physical(bytes(master.fetch(c.size)))
        except Exception as error:
            raise DeviceError(f"cannot UPLOAD {name} for the calibration snapshot: {error}") from None
        value = np.round(physical.astype(np.float64), 7)
        values[name] = {"value": value.tolist() if value.ndim else float(value), "unit": c.unit}
    detail: dict[str, Any] = {"parameters": values}
    try:
        detail["pages"] = {"ecu": int(master.getCalPage(0x01, 0)), "xcp": int(master.getCalPage(0x02, 0))}
    except Exception:  # an ECU without page switching still has its parameters
        pass
    return RecorderEvent(time.time_ns(), CALIBRATION_EVENT, json.dumps(detail))
