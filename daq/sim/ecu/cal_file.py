"""The simulated ECU's pages at power-on, with a parameter file or an ECU image (``daq simulate
--calibration``) on the working page: the reference page stays the car's own data."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from coldphase.errors import BadInputError
from daq.sim.ecu.cal_struct import INSTANCE_NAME, MEMBERS, STRUCT_OFFSET, CalMember, member
from daq.sim.ecu.calibration import CAL_BASE, CAL_BY_NAME, CAL_SIZE, EPK_ADDRESS, EPK_TEXT
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages
from daq.sim.ecu.xcp_slave.errors import XcpCommandError


def pages_from(items: list[str]) -> CalibrationPages:
    """The pages with each item on the working page, in order: a parameter file, or ``NAME=VALUE``."""
    pages = CalibrationPages()
    for item in items:
        if "=" in item and not Path(item).exists():
            name, _, value = item.partition("=")
            try:
                number = float(value)
            except ValueError:
                raise BadInputError(f"--calibration {item!r}: the value is not a number") from None
            _write(pages, "--calibration", name.strip(), number)
        else:
            _write_file(pages, Path(item))
    return pages


def _write_image(pages: CalibrationPages, path: Path) -> None:
    """An image of this ECU's data (its EPK checked) as the working page, as a download would put it."""
    from daq.calibration.image import CalibrationImage

    image = CalibrationImage.load(path)
    held = image.read(EPK_ADDRESS, len(EPK_TEXT)) if image.covers(EPK_ADDRESS, len(EPK_TEXT)) else b""
    if held != EPK_TEXT.encode("latin-1"):
        raise BadInputError(f"{path}: EPK {held.decode('latin-1')!r} is not the simulated ECU's {EPK_TEXT!r}: "
                            f"an image of another version")
    try:
        pages.write(CAL_BASE, image.read(CAL_BASE, CAL_SIZE, "the calibration segment EcuCal"))
    except XcpCommandError as error:
        raise BadInputError(f"{path}: {error}") from None


def _write_file(pages: CalibrationPages, path: Path) -> None:
    from daq.calibration.files import read_file
    from daq.calibration.image import is_image

    if is_image(path):
        _write_image(pages, path)
        return
    for p in read_file(path):
        found = member(p.name)
        if found is not None and p.text is None:
            _write_member(pages, str(path), found, p.values)
            continue
        if p.kind != "value" or p.text is not None:
            raise BadInputError(f"{path}: {p.name} is a scalar: give one number")
        _write(pages, str(path), p.name, float(p.values))


def _write_member(pages: CalibrationPages, where: str, m: CalMember, values: object) -> None:
    """A member of the INSTANCE WarmUp (``cal_struct``): all its values at once."""
    name = f"{INSTANCE_NAME}.{m.member}"
    flat = tuple(float(v) for v in np.asarray(values, dtype=np.float64).ravel())
    if len(flat) != m.count:
        raise BadInputError(f"{where}: {name} holds {m.count} values, not {len(flat)}")
    try:
        pages.write(CAL_BASE + STRUCT_OFFSET + m.offset, m.encode(flat))
    except (XcpCommandError, OverflowError, ValueError):
        raise BadInputError(f"{where}: {name} has a value outside its limits [{m.lower:g}, {m.upper:g}]") from None


def _write(pages: CalibrationPages, where: str, name: str, value: float) -> None:
    found = member(name)
    if found is not None:
        _write_member(pages, where, found, value)
        return
    known = CAL_BY_NAME.get(name)
    if known is None:
        raise BadInputError(f"{where}: {name} is not a parameter of the simulated ECU (it has: "
                            f"{', '.join([*CAL_BY_NAME, *(f'{INSTANCE_NAME}.{m.member}' for m in MEMBERS)])})")
    try:
        pages.write(known.address, known.encode(value))
    except (XcpCommandError, OverflowError, ValueError, struct.error):
        raise BadInputError(f"{where}: {name} = {value:g} is outside its limits "
                            f"[{known.lower:g}, {known.upper:g}]") from None
