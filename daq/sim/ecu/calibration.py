"""The simulated ECU's calibration data: the parameters its cold-start strategy reads.

Each parameter is stored as an ECU would store it (a raw integer with a linear conversion, or a
float) in one calibration segment. The segment has a reference page (flash, page 0: read-only, the data
the ECU was delivered with) and a working page (page 1, RAM, a copy of the reference at power-on) that
XCP may write; the A2L declares both (MEMORY_SEGMENT EcuCal, IF_DATA XCP SEGMENT 0 with its PAGEs).
``SET_CAL_PAGE`` chooses which page the strategy uses and which one XCP accesses, as on a real ECU.
Unlike a real ECU's RAM, the working page survives the simulated key-offs of one ``daq simulate``
process (the soak of an FTP-75), like the paper's programmable ECU that kept the calibration data
applied to it (the pages: ``xcp_slave.cal_pages``). The A2L's CHARACTERISTICs are generated from this
table; the INSTANCE ``WarmUp`` beside them from ``cal_struct``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from daq.sim.params import EngineParams

CAL_BASE = 0x0041_0000
CAL_SIZE = 0x40
PAGE_REFERENCE, PAGE_WORKING = 0, 1
# The EPK: the version of this calibration layout, in flash beside it (MOD_PAR EPK / ADDR_EPK); change it with
# the layout, so an image of the old layout is refused by the new A2L.
EPK_ADDRESS = 0x0041_0100
EPK_TEXT = "coldphase ECU cal 1.0"
PAGES = {"reference": PAGE_REFERENCE, "working": PAGE_WORKING}
_FORMATS = {"FLOAT32_IEEE": "<f", "UBYTE": "<B", "UWORD": "<H", "ULONG": "<I"}


@dataclass(frozen=True)
class CalParameter:
    """One scalar CHARACTERISTIC: physical = raw * factor + offset, within [lower, upper]."""

    name: str
    offset_in_segment: int
    datatype: str
    factor: float
    phys_offset: float
    unit: str
    lower: float
    upper: float
    field: str  # the EngineParams field the strategy reads
    description: str

    @property
    def address(self) -> int:
        return CAL_BASE + self.offset_in_segment

    @property
    def size(self) -> int:
        return struct.calcsize(_FORMATS[self.datatype])

    @property
    def default(self) -> float:
        return float(getattr(EngineParams(), self.field))

    def encode(self, physical: float) -> bytes:
        if self.datatype == "FLOAT32_IEEE":
            return struct.pack("<f", physical)
        return struct.pack(_FORMATS[self.datatype], int(round((physical - self.phys_offset) / self.factor)))

    def decode(self, raw: bytes) -> float:
        (value,) = struct.unpack(_FORMATS[self.datatype], raw)
        return float(value) if self.datatype == "FLOAT32_IEEE" else value * self.factor + self.phys_offset


CAL_PARAMETERS: tuple[CalParameter, ...] = (
    CalParameter("CatHeatEnable", 0x00, "UBYTE", 1.0, 0.0, "-", 0, 1, "cat_heat_enable",
                 "catalyst heating after a cold start: 1 on, 0 off"),
    CalParameter("CatHeatRetard", 0x01, "UBYTE", 0.25, 0.0, "deg", 0, 40, "cat_heat_retard_deg",
                 "spark retard from MBT while the catalyst is heated"),
    CalParameter("CatHeatEvoAdvance", 0x02, "UBYTE", 0.25, 0.0, "deg", 0, 30, "cat_heat_evo_advance_deg",
                 "exhaust valve opened earlier by this while the catalyst is heated"),
    CalParameter("CatHeatMaxCoolant", 0x03, "UBYTE", 1.0, -40.0, "degC", -40, 100, "cat_heat_max_coolant_degc",
                 "a start with the coolant below this is a cold start: the catalyst is heated"),
    CalParameter("CatHeatDuration", 0x04, "UWORD", 0.1, 0.0, "s", 0, 600, "cat_heat_duration_s_at_25c",
                 "end condition: heating stops this long after a cold start at 25 degC"),
    CalParameter("CatHeatDurationPerK", 0x08, "FLOAT32_IEEE", 1.0, 0.0, "s/K", 0, 10,
                 "cat_heat_duration_s_per_k_colder", "end condition: seconds more per K below 25 degC"),
    CalParameter("IdleRaiseCold", 0x0C, "UWORD", 1.0, 0.0, "rpm", 0, 800, "idle_raise_cold_rpm",
                 "idle speed raise at full cold (effect raised_idle)"),
    CalParameter("ColdEnrichFactor", 0x0E, "UWORD", 0.0001, 0.0, "-", 0, 0.25, "cold_enrich_factor",
                 "lambda lowered by this at full cold (effect cold_enrichment)"),
)
CAL_BY_NAME = {p.name: p for p in CAL_PARAMETERS}


def reference_image() -> bytes:
    """The reference page as flashed: every parameter at the simulated car's own value."""
    from daq.sim.ecu.cal_struct import STRUCT_OFFSET, struct_image

    image = bytearray(CAL_SIZE)
    for p in CAL_PARAMETERS:
        image[p.offset_in_segment:p.offset_in_segment + p.size] = p.encode(p.default)
    structure = struct_image()
    image[STRUCT_OFFSET:STRUCT_OFFSET + len(structure)] = structure
    return bytes(image)


def engine_overrides(values: dict[str, float]) -> tuple[tuple[str, float], ...]:
    """The EngineParams fields a calibration changes from the car's own values (``SimConfig.calibration``)."""
    return tuple((CAL_BY_NAME[n].field, v) for n, v in values.items()
                 if abs(v - CAL_BY_NAME[n].default) > 1e-6 * max(1.0, abs(CAL_BY_NAME[n].default)))
