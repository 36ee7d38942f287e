"""The A2L's CHARACTERISTICs (calibration parameters), read with pya2ldb beside ``daq.a2l``'s measurements.

For each one: address, extension, storage type (its RECORD_LAYOUT's FNC_VALUES), number of
values (a VALUE is 1, a VAL_BLK, CURVE or MAP its shape), the COMPU_METHOD both ways
(``physical_to_int`` for a write) and the A2L's limits, which ``daq calibrate`` refuses to
leave. Kept apart from ``daq.a2l`` so the measurement side can change without touching this.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l import DATATYPES, A2lDatabase

KINDS = ("VALUE", "VAL_BLK")  # function values only: a CURVE or MAP also stores its axes


@dataclass
class A2lCharacteristic:
    name: str
    kind: str  # VALUE, VAL_BLK, CURVE, MAP
    address: int
    extension: int
    datatype: str
    shape: tuple[int, ...]  # () for a VALUE
    lower: float
    upper: float
    unit: str
    read_only: bool
    _compu: Any = field(repr=False)

    @property
    def count(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(DATATYPES[self.datatype][1])

    @property
    def size(self) -> int:
        return self.count * self.dtype.itemsize

    def to_physical(self, raw: bytes) -> np.ndarray:
        values = np.frombuffer(raw, dtype=self.dtype, count=self.count).astype(np.float64)
        if isinstance(self._compu, str) or self._compu.conversionType in ("TAB_VERB", "NO_COMPU_METHOD", "IDENTICAL"):
            return values.reshape(self.shape)
        return np.asarray(self._compu.int_to_physical(values), dtype=np.float64).reshape(self.shape)

    def to_raw(self, physical: np.ndarray) -> bytes:
        """Physical values -> the ECU's bytes; outside [lower, upper] is the user's one-line error."""
        physical = np.asarray(physical, dtype=np.float64).reshape(self.shape or (1,))
        if physical.size != self.count:
            raise BadInputError(f"{self.name} holds {self.count} values, not {physical.size}")
        outside = (physical < self.lower) | (physical > self.upper) | ~np.isfinite(physical)
        if outside.any():
            bad = float(physical[outside][0])
            raise BadInputError(f"{self.name} = {bad:g} {self.unit} is outside its limits "
                                f"[{self.lower:g}, {self.upper:g}] in the A2L: nothing written")
        if isinstance(self._compu, str) or self._compu.conversionType in ("NO_COMPU_METHOD", "IDENTICAL"):
            raw = physical
        else:
            raw = np.asarray(self._compu.physical_to_int(physical), dtype=np.float64)
        if self.dtype.kind != "f":
            raw = np.rint(raw)
            info = np.iinfo(self.dtype)
            raw = np.clip(raw, info.min, info.max)
        return raw.astype(self.dtype).tobytes()


def characteristic_names(a2l: A2lDatabase) -> list[str]:
    """Every CHARACTERISTIC of the A2L, in file order."""
    from pya2l import model

    return [name for (name,) in a2l.session.query(model.Characteristic.name).order_by(model.Characteristic.rid)]


def characteristic(a2l: A2lDatabase, name: str) -> A2lCharacteristic:
    """One CHARACTERISTIC by name; unknown names and types that cannot be calibrated are one line."""
    from pya2l.api import inspect

    try:
        c = inspect.Characteristic(a2l.session, name)
    except ValueError:
        known = ", ".join(characteristic_names(a2l)) or "none"
        raise BadInputError(f"{name} is not a CHARACTERISTIC of {a2l.path.name} (it has: {known})") from None
    if c.type not in KINDS:
        raise BadInputError(f"{name} in {a2l.path.name} is a {c.type}: only {', '.join(KINDS)} are supported")
    layout = c.deposit.fncValues if c.deposit is not None else None
    datatype = getattr(layout, "data_type", None) or getattr(layout, "datatype", None)
    if datatype not in DATATYPES:
        raise BadInputError(f"{name} in {a2l.path.name}: FNC_VALUES type {datatype} is not supported")
    shape = tuple(int(d) for d in c.fnc_np_shape) if c.type != "VALUE" else ()
    unit = c.physUnit or getattr(c.compuMethod, "unit", None) or ""
    return A2lCharacteristic(name, c.type, int(c.address), int(c.ecuAddressExtension or 0), datatype, shape,
                             float(c.lowerLimit), float(c.upperLimit), unit, bool(c.readOnly), c.compuMethod)
