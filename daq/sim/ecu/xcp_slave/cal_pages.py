"""The calibration segment's two pages in the simulated ECU: reference (flash) and working (RAM).

Refusals are the XCP error a command answers with (``XcpCommandError``), so the slave's
handlers pass them on unchanged.
"""

from __future__ import annotations

import threading
import zlib

from daq.sim.ecu.cal_struct import outside_limits
from daq.sim.ecu.calibration import CAL_BASE, CAL_PARAMETERS, CAL_SIZE, PAGE_REFERENCE, PAGE_WORKING, reference_image
from daq.sim.ecu.xcp_slave.errors import (
    ERR_ACCESS_DENIED,
    ERR_OUT_OF_RANGE,
    ERR_PAGE_NOT_VALID,
    ERR_WRITE_PROTECTED,
    XcpCommandError,
)


class CalibrationPages:
    """The calibration segment's two pages; which one the ECU and which one XCP use (segment 0). A reference
    longer than the car's own data makes a bigger segment at the same address (a benchmark's 1 MB dataset)."""

    def __init__(self, reference: bytes | None = None) -> None:
        self._pages: dict[int, bytes | bytearray] = {PAGE_REFERENCE: bytes(reference or reference_image())}
        self.size = max(CAL_SIZE, len(self._pages[PAGE_REFERENCE]))
        self._pages[PAGE_WORKING] = bytearray(self._pages[PAGE_REFERENCE])
        self.ecu_page = PAGE_WORKING
        self.xcp_page = PAGE_WORKING
        self._lock = threading.Lock()

    def contains(self, address: int, length: int) -> bool:
        return CAL_BASE <= address and address + length <= CAL_BASE + self.size

    @staticmethod
    def check_page(page: int) -> None:
        if page not in (PAGE_REFERENCE, PAGE_WORKING):
            raise XcpCommandError(ERR_PAGE_NOT_VALID, f"no page {page}")

    def read(self, address: int, length: int, page: int | None = None) -> bytes:
        offset = address - CAL_BASE
        with self._lock:
            return bytes(self._pages[self.xcp_page if page is None else page][offset:offset + length])

    def write(self, address: int, data: bytes) -> None:
        """Write through XCP's page: the reference page is write-protected, a value outside its
        parameter's limits is out of range, and a refused write changes nothing."""
        if not self.contains(address, len(data)):
            raise XcpCommandError(ERR_ACCESS_DENIED, f"0x{address:08X}+{len(data)} is not calibration memory")
        with self._lock:
            if self.xcp_page == PAGE_REFERENCE:
                raise XcpCommandError(ERR_WRITE_PROTECTED, "the reference page is flash")
            offset = address - CAL_BASE
            if offset >= CAL_SIZE:  # past the car's own parameters (a bigger segment): no limits to check
                working = self._pages[PAGE_WORKING]
                if isinstance(working, bytearray):  # the working page always is (RAM)
                    working[offset:offset + len(data)] = data
                    return
            trial = bytearray(self._pages[PAGE_WORKING])
            trial[offset:offset + len(data)] = data
            for p in CAL_PARAMETERS:
                if p.address < address + len(data) and address < p.address + p.size:
                    value = p.decode(bytes(trial[p.offset_in_segment:p.offset_in_segment + p.size]))
                    if not p.lower <= value <= p.upper or value != value:
                        raise XcpCommandError(ERR_OUT_OF_RANGE, f"{p.name} = {value} outside its limits")
            member = outside_limits(bytes(trial))
            if member is not None:
                raise XcpCommandError(ERR_OUT_OF_RANGE, f"{member} outside its limits")
            self._pages[PAGE_WORKING] = trial

    def copy(self, source: int, destination: int) -> None:
        self.check_page(source)
        self.check_page(destination)
        if destination == PAGE_REFERENCE and source != destination:
            raise XcpCommandError(ERR_WRITE_PROTECTED, "the reference page is flash")
        with self._lock:
            self._pages[destination] = bytearray(self._pages[source])

    def checksum(self, address: int, length: int) -> int:
        """XCP_CRC_32 (the CRC of zlib) over XCP's page."""
        return zlib.crc32(self.read(address, length)) & 0xFFFF_FFFF

    def values(self) -> dict[str, float]:
        """Every parameter as the strategy sees it: on the ECU's page, in physical units."""
        return {p.name: p.decode(self.read(p.address, p.size, self.ecu_page)) for p in CAL_PARAMETERS}
