"""A large A2L for the load benchmark: the shipped ECU's A2L plus N generated MEASUREMENTs.

Each extra measurement has its own LINEAR COMPU_METHOD every 10th, a default event list
every other one, and addresses beyond the simulated ECU's RAM (never measured), so the
file resembles a real ECU's A2L in size per measurement (~500 bytes) and in the keywords
that cost the parser time.
"""

from __future__ import annotations

from daq.sim.ecu.a2l_gen import generate_a2l

_MEASUREMENT = """    /begin MEASUREMENT Gen_{i:05d} "generated measurement {i} of the load benchmark"
      {dtype} {compu} 0 0 -1000000 1000000
      ECU_ADDRESS 0x{address:08X}
      FORMAT "%8.3"
      PHYS_UNIT "{unit}"
{if_data}    /end MEASUREMENT
"""
_IF_DATA = """      /begin IF_DATA XCP
        /begin DAQ_EVENT VARIABLE
          /begin DEFAULT_EVENT_LIST EVENT 0x{event:04X} /end DEFAULT_EVENT_LIST
        /end DAQ_EVENT
      /end IF_DATA
"""
_COMPU = '    /begin COMPU_METHOD CM_Gen_{i:05d} "" LINEAR "%8.3" "{unit}" COEFFS_LINEAR {a} {b} /end COMPU_METHOD\n'
_TYPES = ("UBYTE", "SWORD", "ULONG", "FLOAT32_IEEE", "A_INT64")
_UNITS = ("rpm", "degC", "bar", "%", "V")


def big_a2l(count: int) -> str:
    """The shipped A2L with ``count`` extra measurements (and count / 10 conversions)."""
    parts = []
    for i in range(count):
        compu = f"CM_Gen_{i:05d}" if i % 10 == 0 else "NO_COMPU_METHOD"
        if i % 10 == 0:
            parts.append(_COMPU.format(i=i, unit=_UNITS[i % 5], a=0.5 + i % 7, b=-(i % 40)))
        parts.append(_MEASUREMENT.format(
            i=i, dtype=_TYPES[i % 5], compu=compu, address=0x10000000 + 8 * i, unit=_UNITS[i % 5],
            if_data=_IF_DATA.format(event=i % 2) if i % 2 == 0 else ""))
    return generate_a2l().replace("  /end MODULE", "".join(parts) + "  /end MODULE")
