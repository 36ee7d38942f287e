"""The simulated ECU's memory image: where each contract variable lives, as an A2L would say.

The XCP slave serves reads (SHORT_UPLOAD, UPLOAD, DAQ) from this image; the
simulator writes it every raster tick. Addresses and types here are the single
source for the shipped A2L (dbc/ecu.a2l).
"""

from __future__ import annotations

import struct
import threading
from dataclasses import dataclass

RAM_BASE = 0x0040_0000
RAM_SIZE = 0x400


@dataclass(frozen=True)
class EcuVariable:
    name: str
    address: int
    datatype: str  # A2L datatype: FLOAT32_IEEE, UBYTE, ULONG
    unit: str
    raster: str  # XCP event that samples it: "10ms" or "100ms"
    description: str

    @property
    def struct_format(self) -> str:
        return {"FLOAT32_IEEE": "<f", "UBYTE": "<B", "ULONG": "<I", "UWORD": "<H"}[self.datatype]

    @property
    def size(self) -> int:
        return struct.calcsize(self.struct_format)


ECU_VARIABLES: tuple[EcuVariable, ...] = (
    EcuVariable("IgnAngleAct", RAM_BASE + 0x00, "FLOAT32_IEEE", "deg BTDC", "10ms",
                "spark advance actually applied"),
    EcuVariable("IgnAngleMbt", RAM_BASE + 0x04, "FLOAT32_IEEE", "deg BTDC", "10ms",
                "MBT (optimum) spark advance for the operating point"),
    EcuVariable("ExhValveOpen", RAM_BASE + 0x08, "FLOAT32_IEEE", "deg", "10ms",
                "exhaust valve opening, crank degrees from BDC: positive after BDC, negative before"),
    EcuVariable("LambdaAct", RAM_BASE + 0x0C, "FLOAT32_IEEE", "-", "10ms",
                "relative air-fuel ratio"),
    EcuVariable("InjFuelMassFlow", RAM_BASE + 0x10, "FLOAT32_IEEE", "g/s", "10ms",
                "fuel mass flow the ECU computes from injector timing"),
    EcuVariable("CatHeatActive", RAM_BASE + 0x14, "UBYTE", "-", "100ms",
                "1 while the catalyst-heating strategy runs"),
)

VARIABLES_BY_NAME = {v.name: v for v in ECU_VARIABLES}


class EcuMemory:
    """A byte image of the ECU's RAM, safe to write from the simulator and read from the slave."""

    def __init__(self, base: int = RAM_BASE, size: int = RAM_SIZE) -> None:
        self.base = base
        self._image = bytearray(size)
        self._lock = threading.Lock()

    def write_values(self, values: dict[str, float]) -> None:
        with self._lock:
            for name, value in values.items():
                var = VARIABLES_BY_NAME[name]
                raw = int(round(value)) if var.datatype != "FLOAT32_IEEE" else float(value)
                struct.pack_into(var.struct_format, self._image, var.address - self.base, raw)

    def contains(self, address: int, length: int) -> bool:
        return self.base <= address and address + length <= self.base + len(self._image)

    def read(self, address: int, length: int) -> bytes:
        """Bytes at an absolute address; raises IndexError outside the image (XCP: ERR_ACCESS_DENIED)."""
        if not self.contains(address, length):
            raise IndexError(f"0x{address:08X}+{length} is outside the ECU RAM image")
        with self._lock:
            offset = address - self.base
            return bytes(self._image[offset:offset + length])

    def value(self, name: str) -> float:
        var = VARIABLES_BY_NAME[name]
        return struct.unpack(var.struct_format, self.read(var.address, var.size))[0]
