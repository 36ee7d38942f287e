"""The simulated ECU's pages at power-on, with a parameter file (``daq simulate --calibration``) on
the working page: the reference page stays the car's own data."""

from __future__ import annotations

import struct
from pathlib import Path

from coldphase.errors import BadInputError
from daq.sim.ecu.calibration import CAL_BY_NAME
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages
from daq.sim.ecu.xcp_slave.errors import XcpCommandError


def pages_from_file(path: Path | None) -> CalibrationPages:
    pages = CalibrationPages()
    if path is None:
        return pages
    from daq.calibration.params import read_file

    for p in read_file(path):
        known = CAL_BY_NAME.get(p.name)
        if known is None:
            raise BadInputError(f"{path}: {p.name} is not a parameter of the simulated ECU "
                                f"(it has: {', '.join(CAL_BY_NAME)})")
        if p.kind != "value" or p.text is not None:
            raise BadInputError(f"{path}: {p.name} is a scalar: give one number")
        try:
            pages.write(known.address, known.encode(float(p.values)))
        except (XcpCommandError, OverflowError, ValueError, struct.error):
            raise BadInputError(f"{path}: {p.name} = {float(p.values):g} is outside its limits "
                                f"[{known.lower:g}, {known.upper:g}]") from None
    return pages
