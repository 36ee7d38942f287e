"""The simulated ECU's calibration as an ECU image: its reference page (the car's own data) and its EPK, as
Intel HEX beside its A2L (``dbc/ecu.hex``, from ``python -m daq.sim.ecu.a2l_gen --image dbc/ecu.hex``), so
an offline dataset of this ECU exists and the round trip image -> ECU -> image can be tested."""

from __future__ import annotations

from pathlib import Path

import bincopy

from daq.sim.ecu.calibration import CAL_BASE, EPK_ADDRESS, EPK_TEXT, reference_image


def image_text() -> str:
    """The image as Intel HEX: the calibration segment's reference page, then the EPK."""
    image = bincopy.BinFile()
    image.add_binary(reference_image(), CAL_BASE)
    image.add_binary(EPK_TEXT.encode("latin-1"), EPK_ADDRESS)
    return image.as_ihex()


def write_image(path: str | Path) -> None:
    Path(path).write_text(image_text(), encoding="ascii")
