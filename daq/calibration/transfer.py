"""A dataset's way to and from the ECU as a whole: an image downloaded to the working page of every
calibration segment the A2L declares, each segment then checked with XCP BUILD_CHECKSUM (the checksum the
slave reports, computed over the image's bytes with pyxcp's own ``pyxcp.checksum``); and the working page
uploaded into an image, the EPK's bytes with it.
"""

from __future__ import annotations

import sys
from pyxcp import checksum

from coldphase.errors import BadInputError, DeviceError
from daq.a2l.epk import a2l_epk
from daq.a2l.segments import Segment
from daq.calibration.client import CalibrationClient
from daq.calibration.image import CalibrationImage


def _writable(client: CalibrationClient) -> list[Segment]:
    found = [s for s in client.segments() if s.page("working") is not None]
    if not found:
        raise BadInputError(f"{client.a2l.path.name} declares no calibration segment with a working page: "
                            f"nothing to download to")
    return found


DEFAULT_CHECKSUM_BLOCK = 0xFFFF  # where the A2L declares no MAX_BLOCK_SIZE: what XCPlite declares


def _checksum(client: CalibrationClient, segment: Segment, data: bytes) -> str:
    """BUILD_CHECKSUM over the segment on the ECU, block by block of at most the segment's MAX_BLOCK_SIZE,
    against the same checksum over the same bytes of ``data``."""
    step = segment.checksum_block or DEFAULT_CHECKSUM_BLOCK
    kind = ""
    for offset in range(0, len(data), step):
        block = data[offset:offset + step]
        kind, value = client.build_checksum(segment.address + offset, 0, len(block))
        try:
            expected = int(checksum.check(block, kind))
        except NotImplementedError:
            raise DeviceError(f"segment {segment.name}: the ECU's checksum {kind} cannot be computed here") from None
        if value != expected:
            where = f"0x{segment.address + offset:08X}+{len(block)}"
            raise DeviceError(f"segment {segment.name}: the ECU's {kind} 0x{value:X} over {where} is not the "
                              f"image's 0x{expected:X}: the working page does not hold the image")
    blocks = -(-len(data) // step)
    return f"{kind}" + (f" over {blocks} blocks" if blocks > 1 else "")


def download(client: CalibrationClient, image: CalibrationImage, *, quiet: bool = False) -> None:
    """Every writable segment the image holds onto the working page (ECU and XCP put there first), then
    checked by BUILD_CHECKSUM; a segment the image holds only in part is refused before a byte is sent."""
    segments = _writable(client)
    held = [s for s in segments if image.covers(s.address, s.size)]
    partial = [s for s in segments if s not in held and image.overlaps(s.address, s.size)]
    if partial:
        raise BadInputError(f"{image.path.name} holds segment {partial[0].name} (0x{partial[0].address:08X}+"
                            f"{partial[0].size}) only in part: nothing downloaded")
    if not held:
        raise BadInputError(f"{image.path.name} holds none of the calibration segments of {client.a2l.path.name}")
    client.set_page("working")
    for segment in held:
        data = image.read(segment.address, segment.size)
        client.write_bytes(segment.address, 0, data)
        done = _checksum(client, segment, data)
        if not quiet:
            print(f"downloaded segment {segment.name} ({segment.size} bytes at 0x{segment.address:08X}) to the "
                  f"working page: BUILD_CHECKSUM {done} as the image's", file=sys.stderr)


def upload(client: CalibrationClient, target: CalibrationImage) -> int:
    """The working page of every declared segment (and the EPK's bytes) into ``target``; bytes read."""
    client.set_page("working")
    spans = [(s.address, s.size) for s in _writable(client)]
    epk = a2l_epk(client.a2l)
    if epk is not None and not any(a <= epk.address and epk.address + epk.size <= a + n for a, n in spans):
        spans.append((epk.address, epk.size))
    for address, size in spans:
        target.write(address, client.read_bytes(address, 0, size))
    return sum(size for _, size in spans)

