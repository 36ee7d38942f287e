"""An XCP calibration session with pyxcp: CHARACTERISTICs read by UPLOAD, written by DOWNLOAD or
SHORT_DOWNLOAD and read back, calibration pages switched (SET_CAL_PAGE / GET_CAL_PAGE).

Values are physical (the A2L's COMPU_METHOD both ways). A write is checked against the A2L's
limits before anything is sent, then read back and checked with BUILD_CHECKSUM; what the ECU
refuses is one line naming the XCP error (ERR_WRITE_PROTECTED on the reference page, ...).
"""

from __future__ import annotations

import zlib
from contextlib import suppress
from dataclasses import dataclass, replace
from typing import Any

import can
import numpy as np
from pyxcp.master import Master
from pyxcp.types import XcpError, XcpResponseError

from coldphase.errors import BadInputError, DeviceError, UserError
from daq.a2l.database import A2lDatabase
from daq.a2l.cal import A2lCharacteristic
from daq.a2l.cal_record import place
from daq.a2l.cal_names import characteristic
from daq.a2l.segments import Segment, declared_segments
from daq.calibration.pages import MODE_ECU, MODE_XCP, PageState, page_states, pages_for
from daq.xcp import seed_key
from daq.xcp.connection import check_slave, pyxcp_application

CHECKSUM_CRC32 = "XCP_CRC_32"


@dataclass(frozen=True)
class Endpoint:
    transport: str  # can | udp | tcp
    host: str | None = None
    port: int | None = None
    can_interface: str = "virtual"
    can_channel: Any = None
    timeout_s: float = 1.0
    seed_key: str | None = None  # --xcp-seed-key (daq/xcp/seed_key.py)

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
        self._app = pyxcp_application(a2l, endpoint.transport, endpoint.host, endpoint.port, endpoint.timeout_s)
        seed_key.configure(self._app, endpoint.seed_key)
        if endpoint.transport != "can":  # the address the A2L's transport block gave, where the options gave none
            endpoint = replace(endpoint, host=self._app.transport.eth.host, port=self._app.transport.eth.port)
        self.endpoint = endpoint
        self._bus: can.BusABC | None = None
        self.master: Master | None = None
        self.calpag = False  # the slave's CONNECT answer offers calibration and paging (set on connect)
        self._unlocked = False  # CAL/PAG unlocked by seed & key where the slave locks it (before the first write)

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
        try:
            check_slave(self.a2l, self.master.slaveProperties, where)
        except UserError:
            self.__exit__(None, None, None)
            raise
        # UPLOAD is a standard command: a slave that offers no CAL/PAG resource (XCPlite V6.4's C_Demo, whose
        # parameters are in RAM) is still read; what writes or switches pages is refused (``_writable``)
        self.calpag = bool(self.master.slaveProperties.supportsCalpag)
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
        except Exception as error:  # a timeout is no refusal: the slave may have died on the command
            verb = "did not answer" if type(error).__name__ == "XcpTimeoutError" else "refused"
            raise DeviceError(f"the ECU {verb} {what}: {xcp_error_name(error)}") from None

    @property
    def _master(self) -> Master:
        """The connected master: the client is used inside ``with`` (``__enter__`` connects)."""
        if self.master is None:
            raise RuntimeError("CalibrationClient used outside its with block")
        return self.master

    def characteristic(self, name: str) -> A2lCharacteristic:
        return characteristic(self.a2l, name)

    def read(self, c: A2lCharacteristic) -> np.ndarray:
        """The physical value(s) on the page XCP accesses (UPLOAD)."""
        return c.to_physical(self.read_raw(c))

    def read_raw(self, c: A2lCharacteristic) -> bytes:
        place(c, lambda address, size: self.read_bytes(address, c.extension, size))  # its axes first, if in memory
        self._call(f"SET_MTA for {c.name}", self._master.setMta, c.address, c.extension)
        return bytes(self._call(f"reading {c.name}", self._master.fetch, c.size))

    def read_bytes(self, address: int, extension: int, size: int) -> bytes:
        """``size`` bytes from the page XCP accesses (UPLOAD)."""
        self._call(f"SET_MTA 0x{address:08X}", self._master.setMta, address, extension)
        return bytes(self._call(f"reading 0x{address:08X}+{size}", self._master.fetch, size))

    def write_points(self, c: A2lCharacteristic, address: int, data: bytes) -> None:
        """A STD_AXIS's points into its record (after ``write`` of its values checked the page), read back."""
        self.write_bytes(address, c.extension, data)
        if self.read_bytes(address, c.extension, len(data)) != data:
            raise DeviceError(f"{c.name}: its axis points at 0x{address:08X} do not read back as written")

    def write_bytes(self, address: int, extension: int, data: bytes) -> None:
        """``data`` onto the page XCP accesses (DOWNLOAD, DOWNLOAD_NEXT in master block mode)."""
        self._push(f"writing 0x{address:08X}+{len(data)}", address, extension, data)

    def _writable(self, what: str) -> None:
        """Before a write or a page switch: the slave has CAL/PAG, unlocked where seed & key locks it (once; reads
        are UPLOADs, standard commands that need no key)."""
        if not self.calpag:
            raise DeviceError(f"the XCP slave on {self.endpoint.describe()} has no calibration (CAL/PAG) resource: "
                              f"{what} refused, nothing written")
        if not self._unlocked:
            seed_key.unlock(self._master, self.endpoint.describe(), ("calpag",))
            self._unlocked = True

    def _push(self, what: str, address: int, extension: int, data: bytes) -> None:
        """pyxcp's ``push`` where its blocks are right (CAN); else one DOWNLOAD per packet after one SET_MTA:
        pyxcp 0.29 announces a block of up to 255 bytes but sends what the first packet does not hold (on
        Ethernet, MAX_CTO 255: 253 bytes) as a new DOWNLOAD instead of DOWNLOAD_NEXT, so a slave keeps only
        the tail."""
        self._writable(what)
        properties = self._master.slaveProperties
        step = properties.maxCto - 2
        if not properties.masterBlockMode or step * properties.maxBs < 255:  # CAN: its blocks are right
            if data:
                self._call(what, self._master.push, address, extension, data)
            return
        # each DOWNLOAD moves the MTA on past its bytes; a push per packet set it again, two round trips a packet
        self._call(what, self._master.setMta, address, extension)
        for offset in range(0, len(data), step):
            self._call(what, self._master.download, data[offset:offset + step])

    def build_checksum(self, address: int, extension: int, size: int) -> tuple[str, int]:
        """BUILD_CHECKSUM over ``size`` bytes: (the checksum type the slave reports, its value)."""
        self._call(f"SET_MTA 0x{address:08X}", self._master.setMta, address, extension)
        answer = self._call(f"BUILD_CHECKSUM over 0x{address:08X}+{size}", self._master.buildChecksum, size)
        return str(answer.checksumType).split(".")[-1], int(answer.checksum)

    def describe(self) -> str:
        return f"the ECU ({self.endpoint.describe()})"

    def write(self, c: A2lCharacteristic, physical: Any) -> np.ndarray:
        """Write ``physical`` (checked against the A2L's limits first), read it back, compare the
        slave's checksum; returns the value read back."""
        if c.read_only:
            raise BadInputError(f"{c.name} is READ_ONLY in {self.a2l.path.name}: nothing written")
        self._writable(f"writing {c.name}")
        if c.segment is not None and c.segment.single_page is None:  # one page: nothing to be on the wrong one
            page = int(self._call("GET_CAL_PAGE", self._master.getCalPage, MODE_XCP, c.segment.number))
            if c.segment.role(page) == "reference":
                raise BadInputError(f"{c.name}: XCP is on the reference page {page} of segment {c.segment.name}, "
                                    f"which the A2L declares read-only: nothing written (give --page working)")
        place(c, lambda address, size: self.read_bytes(address, c.extension, size))  # where its values are
        raw = c.to_raw(physical)
        master = self._master
        if len(raw) <= master.slaveProperties.maxCto - 8:
            self._call(f"writing {c.name}", master.shortDownload, c.address, c.extension, raw)
        else:
            self._push(f"writing {c.name}", c.address, c.extension, raw)
        back = self.read_raw(c)
        if back != raw:
            raise DeviceError(f"{c.name} reads back {c.to_physical(back)} after writing {c.to_physical(raw)}")
        self._call(f"SET_MTA for {c.name}", master.setMta, c.address, c.extension)
        answer = self._call(f"BUILD_CHECKSUM over {c.name}", master.buildChecksum, c.size)
        if str(answer.checksumType) == CHECKSUM_CRC32 and answer.checksum != zlib.crc32(raw):
            raise DeviceError(f"{c.name}: the ECU's checksum 0x{answer.checksum:08X} is not that of what was written")
        return c.to_physical(back)

    def segments(self) -> list[Segment]:
        """The calibration segments the A2L declares pages for (MEMORY_SEGMENT ... IF_DATA XCP SEGMENT)."""
        return declared_segments(self.a2l)

    def set_page(self, role: str) -> None:
        """The ECU runs on, and XCP accesses, each segment's ``role`` page ("working" or "reference"), as
        the A2L declares it per segment (SET_CAL_PAGE per segment)."""
        self._writable(f"switching to the {role} page")
        for segment, page in pages_for(self.a2l, role):
            if segment.single_page is not None:  # its one page is the one asked for (pages_for checked the role)
                continue
            self._call(f"SET_CAL_PAGE {role} (segment {segment.name} page {page})", self._master.setCalPage,
                       MODE_ECU | MODE_XCP, segment.number, page)

    def pages(self) -> list[PageState]:
        """Per declared segment (segment 0 when the A2L declares none): the page the ECU and XCP are on."""
        if not self.calpag:
            return []  # a slave without CAL/PAG has no pages to ask for (describe says so)
        segments: list[Segment | None] = list(self.segments())
        return page_states(segments or [None],
                           lambda mode, number: self._call("GET_CAL_PAGE", self._master.getCalPage, mode, number))

    def copy_page(self, source: str, target: str) -> None:
        """COPY_CAL_PAGE from the ``source`` page to the ``target`` page of every declared segment."""
        self._writable(f"COPY_CAL_PAGE {source} -> {target}")
        for (segment, page_from), (_, page_to) in zip(pages_for(self.a2l, source), pages_for(self.a2l, target)):
            self._call(f"COPY_CAL_PAGE {source} -> {target} (segment {segment.name})", self._master.copyCalPage,
                       segment.number, page_from, segment.number, page_to)
