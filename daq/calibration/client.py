"""An XCP calibration session with pyxcp: CHARACTERISTICs read by UPLOAD, written by DOWNLOAD or
SHORT_DOWNLOAD and read back, calibration pages switched (SET_CAL_PAGE / GET_CAL_PAGE).

Values are physical (the A2L's COMPU_METHOD both ways). A write is checked against the A2L's
limits before anything is sent, then read back and checked with BUILD_CHECKSUM; what the ECU
refuses is one line naming the XCP error (ERR_WRITE_PROTECTED on the reference page, ...).
"""

from __future__ import annotations

import zlib
from contextlib import suppress
from dataclasses import dataclass
from typing import Any

import can
import numpy as np
from pyxcp.master import Master
from pyxcp.types import XcpError, XcpResponseError

from coldphase.errors import BadInputError, DeviceError, UserError
from daq.a2l import A2lDatabase
from daq.a2l_cal import A2lCharacteristic, characteristic
from daq.sources.xcp.source import pyxcp_application

PAGES = {"reference": 0, "working": 1}
PAGE_NAMES = {v: k for k, v in PAGES.items()}
MODE_ECU, MODE_XCP, MODE_ALL = 0x01, 0x02, 0x80
CHECKSUM_CRC32 = "XCP_CRC_32"


@dataclass(frozen=True)
class Endpoint:
    transport: str  # can | udp | tcp
    host: str | None = None
    port: int | None = None
    can_interface: str = "virtual"
    can_channel: Any = None
    timeout_s: float = 1.0

    def describe(self) -> str:
        if self.transport == "can":
            return f"CAN {self.can_interface}:{self.can_channel}"
        return f"{self.transport.upper()} {self.host or '(A2L host)'}:{self.port or '(A2L port)'}"


def xcp_error_name(error: BaseException) -> str:
    """ERR_WRITE_PROTECTED, ... for an XCP error packet; the exception's first line otherwise."""
    if isinstance(error, XcpResponseError):
        code = error.get_error_code()
        with suppress(Exception):
            return XcpError(code).name if isinstance(code, int) else str(code).split(".")[-1]
        return str(code)
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__


class CalibrationClient:
    """Use as a context manager: connected on entry, disconnected on exit."""

    def __init__(self, a2l: A2lDatabase, endpoint: Endpoint) -> None:
        self.a2l = a2l
        self.endpoint = endpoint
        self._app = pyxcp_application(a2l, endpoint.transport, endpoint.host, endpoint.port, endpoint.timeout_s)
        self._bus: can.BusABC | None = None
        self.master: Master | None = None

    def __enter__(self) -> "CalibrationClient":
        where = self.endpoint.describe()
        try:
            if self.endpoint.transport == "can":
                self._bus = can.Bus(interface=self.endpoint.can_interface, channel=self.endpoint.can_channel)
            self.master = Master("can" if self._bus else "eth", config=self._app, transport_layer_interface=self._bus)
            self.master.__enter__()
            self.master.connect()
            if self.master.slaveProperties.optionalCommMode:
                self.master.getCommModeInfo()
        except Exception as error:
            self.__exit__(None, None, None)
            raise DeviceError(f"no XCP slave answers on {where}: {xcp_error_name(error)}") from None
        if not self.master.slaveProperties.supportsCalpag:
            self.__exit__(None, None, None)
            raise DeviceError(f"the XCP slave on {where} has no calibration (CAL/PAG) resource")
        return self

    def __exit__(self, *exc: object) -> None:
        if self.master is not None:
            with suppress(Exception):
                self.master.disconnect()
            with suppress(Exception):
                self.master.__exit__(None, None, None)
            self.master = None
        if self._bus is not None:
            with suppress(Exception):
                self._bus.shutdown()
            self._bus = None

    def _call(self, what: str, function: Any, *args: Any) -> Any:
        try:
            return function(*args)
        except UserError:
            raise
        except Exception as error:
            raise DeviceError(f"the ECU refused {what}: {xcp_error_name(error)}") from None

    def characteristic(self, name: str) -> A2lCharacteristic:
        return characteristic(self.a2l, name)

    def read(self, c: A2lCharacteristic) -> np.ndarray:
        """The physical value(s) on the page XCP accesses (UPLOAD)."""
        return c.to_physical(self.read_raw(c))

    def read_raw(self, c: A2lCharacteristic) -> bytes:
        self._call(f"SET_MTA for {c.name}", self.master.setMta, c.address, c.extension)
        return bytes(self._call(f"reading {c.name}", self.master.fetch, c.size))

    def write(self, c: A2lCharacteristic, physical: Any) -> np.ndarray:
        """Write ``physical`` (checked against the A2L's limits first), read it back, compare the
        slave's checksum; returns the value read back."""
        if c.read_only:
            raise BadInputError(f"{c.name} is READ_ONLY in {self.a2l.path.name}: nothing written")
        raw = c.to_raw(physical)
        master = self.master
        if len(raw) <= master.slaveProperties.maxCto - 8:
            self._call(f"writing {c.name}", master.shortDownload, c.address, c.extension, raw)
        else:
            self._call(f"writing {c.name}", master.push, c.address, c.extension, raw)
        back = self.read_raw(c)
        if back != raw:
            raise DeviceError(f"{c.name} reads back {c.to_physical(back)} after writing {c.to_physical(raw)}")
        self._call(f"SET_MTA for {c.name}", master.setMta, c.address, c.extension)
        answer = self._call(f"BUILD_CHECKSUM over {c.name}", master.buildChecksum, c.size)
        if str(answer.checksumType) == CHECKSUM_CRC32 and answer.checksum != zlib.crc32(raw):
            raise DeviceError(f"{c.name}: the ECU's checksum 0x{answer.checksum:08X} is not that of what was written")
        return c.to_physical(back)

    def set_page(self, page: str) -> None:
        """The ECU runs on, and XCP accesses, ``page`` ("working" or "reference") in every segment."""
        self._call(f"SET_CAL_PAGE {page}", self.master.setCalPage, MODE_ECU | MODE_XCP | MODE_ALL, 0, PAGES[page])

    def pages(self) -> dict[str, str]:
        """Which page the ECU runs on and which one XCP accesses (segment 0)."""
        ecu = self._call("GET_CAL_PAGE", self.master.getCalPage, MODE_ECU, 0)
        xcp = self._call("GET_CAL_PAGE", self.master.getCalPage, MODE_XCP, 0)
        return {"ecu": PAGE_NAMES.get(ecu, str(ecu)), "xcp": PAGE_NAMES.get(xcp, str(xcp))}

    def copy_page(self, source: str, target: str) -> None:
        self._call(f"COPY_CAL_PAGE {source} -> {target}", self.master.copyCalPage, 0, PAGES[source], 0, PAGES[target])
