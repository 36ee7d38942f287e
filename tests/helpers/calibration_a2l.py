"""The simulated ECU's A2L with its calibration segment grown and generated CHARACTERISTICs in it: VALUE, VAL_BLK
of 16, CURVE of 16 and MAP of 8 x 8 on fixed axes, in turn. For the test that counts the A2L layer's queries and
the benchmark that times a 1 MB image, which need the same kinds of parameter at known addresses."""

from __future__ import annotations

from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.calibration import CAL_BASE, CAL_SIZE

FIRST = 0x200  # the generated parameters start here, past the car's own and its EPK
_LAYOUT = "    /begin RECORD_LAYOUT RL_GEN_U16 FNC_VALUES 1 UWORD ROW_DIR DIRECT /end RECORD_LAYOUT\n"
_AXIS = ("        /begin AXIS_DESCR FIX_AXIS NO_INPUT_QUANTITY NO_COMPU_METHOD {n} 0 {top}\n"
         "          FIX_AXIS_PAR_DIST 0 10 {n}\n        /end AXIS_DESCR\n")
KINDS = (("VALUE", 2, ""), ("VAL_BLK", 32, "      MATRIX_DIM 16\n"), ("CURVE", 32, _AXIS.format(n=16, top=150)),
         ("MAP", 128, _AXIS.format(n=8, top=70) * 2))


def generated_calibration_a2l(count: int, segment: int, name: str = "Gen_{i:04d}") -> str:
    """The A2L text with ``count`` parameters named by ``name`` (a format of ``i``) in a segment of ``segment``
    bytes; ValueError when they do not fit."""
    parts, address = [_LAYOUT], CAL_BASE + FIRST
    for i in range(count):
        kind, size, extra = KINDS[i % len(KINDS)]
        parts.append(f'    /begin CHARACTERISTIC {name.format(i=i)} "generated parameter {i}"\n'
                     f"      {kind} 0x{address:08X} RL_GEN_U16 0 NO_COMPU_METHOD 0 65535\n{extra}"
                     f"    /end CHARACTERISTIC\n")
        address += size
    if address > CAL_BASE + segment:
        raise ValueError(f"{count} parameters do not fit in {segment} bytes")
    text = generate_a2l().replace(f"0x{CAL_BASE:08X} 0x{CAL_SIZE:X}", f"0x{CAL_BASE:08X} 0x{segment:X}")
    return text.replace("  /end MODULE", "".join(parts) + "  /end MODULE")
