"""The XCP protocol layer of the simulated ECU: one command packet in, response packets out.

Byte layouts follow ASAM MCD-1 XCP 1.x, part 2 (Intel byte order, byte address
granularity). One ``ProtocolSession`` serves one transport; it knows nothing of
sockets or CAN. Unknown commands answer ERR_CMD_UNKNOWN, short packets
ERR_CMD_SYNTAX, bad parameters ERR_OUT_OF_RANGE, memory outside the RAM image
ERR_ACCESS_DENIED, allocation out of order ERR_SEQUENCE. While disconnected the
slave stays silent to everything but CONNECT, as the standard requires. The calibration
commands (CAL/PAG) are ``cal_commands``'s, on the ECU's calibration pages (``cal_pages``).
"""

from __future__ import annotations

import struct
import threading
import zlib
from dataclasses import dataclass
from typing import Callable

from daq.sim.ecu.a2l_gen import A2L_NAME, EVENTS, EventSpec
from daq.sim.ecu.calibration import EPK_ADDRESS, EPK_TEXT
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave.cal_commands import (COPY_CAL_PAGE, DOWNLOAD, DOWNLOAD_NEXT, MAX_BS, SET_CAL_PAGE,
                                                SHORT_DOWNLOAD, CalCommands)
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages
from daq.sim.ecu.xcp_slave.clock import EcuClock
from daq.sim.ecu.xcp_slave.daq import TIMESTAMP_SIZE, DaqEngine, DaqLimits
from daq.sim.ecu.xcp_slave.seed_key import SeedKeyLock
from daq.sim.ecu.xcp_slave.errors import (
    ERR_ACCESS_DENIED,
    ERR_CMD_SYNCH,
    ERR_CMD_SYNTAX,
    ERR_CMD_UNKNOWN,
    ERR_OUT_OF_RANGE,
    XcpCommandError,
)

PID_RES = 0xFF
PID_ERR = 0xFE
EV_SESSION_TERMINATED = bytes((0xFD, 0x07))  # EV packet: the slave ended the session on its own

CONNECT = 0xFF
DISCONNECT = 0xFE
GET_STATUS = 0xFD
SYNCH = 0xFC
GET_COMM_MODE_INFO = 0xFB
GET_ID = 0xFA
SET_MTA = 0xF6
UPLOAD = 0xF5
SHORT_UPLOAD = 0xF4
SET_DAQ_PTR = 0xE2
WRITE_DAQ = 0xE1
SET_DAQ_LIST_MODE = 0xE0
START_STOP_DAQ_LIST = 0xDE
START_STOP_SYNCH = 0xDD
GET_DAQ_CLOCK = 0xDC
GET_DAQ_PROCESSOR_INFO = 0xDA
GET_DAQ_RESOLUTION_INFO = 0xD9
GET_DAQ_EVENT_INFO = 0xD7
FREE_DAQ = 0xD6
ALLOC_DAQ = 0xD5
ALLOC_ODT = 0xD4
ALLOC_ODT_ENTRY = 0xD3
GET_SEED = 0xF8
UNLOCK = 0xF7

RESOURCE_CAL_PAG = 0x01
RESOURCE_DAQ = 0x04
DAQ_RESOURCE_COMMANDS = (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY, SET_DAQ_PTR, WRITE_DAQ, SET_DAQ_LIST_MODE,
                         START_STOP_DAQ_LIST, START_STOP_SYNCH)
CAL_RESOURCE_COMMANDS = (DOWNLOAD, DOWNLOAD_NEXT, SHORT_DOWNLOAD, SET_CAL_PAGE, COPY_CAL_PAGE)
COMM_MODE_OPTIONAL = 0x80
COMM_OPTIONAL_MASTER_BLOCK = 0x01
COMM_MODE_SLAVE_BLOCK = 0x40
SESSION_DAQ_RUNNING = 0x40
DAQ_PROPERTIES = 0x01 | 0x02 | 0x10  # dynamic, prescaler, timestamps
TIMESTAMP_MODE = (3 << 4) | 0x08 | TIMESTAMP_SIZE  # UNIT_1US, fixed, 4 bytes
EVENT_PROPERTIES = 0x40 | 0x04  # consistency per DAQ list, DAQ direction
XCP_VERSION = 0x01


@dataclass(frozen=True)
class SessionLimits:
    """What a transport allows: MAX_CTO / MAX_DTO and the DAQ limits derived from them."""

    max_cto: int
    max_dto: int
    max_daq: int = 8
    max_odt_entry_size: int = 255
    # Some slaves report MAX_DAQ as the dynamic lists allocated so far (0 before ALLOC_DAQ),
    # as the standard allows; ALLOC_DAQ still accepts up to ``max_daq``.
    max_daq_counts_allocated: bool = False
    # Optional commands this slave lacks (ERR_CMD_UNKNOWN), as slaves we did not write may: GET_DAQ_CLOCK...
    lacks: frozenset[int] = frozenset()
    # CONNECT's ADDRESS_GRANULARITY (0 byte, 1 word, 2 dword): only what it answers, for a master's check; the
    # memory stays byte-addressed
    address_granularity: int = 0
    # resources each CONNECT locks behind seed & key (seed_key.py), as a production ECU's; none by default
    locked: int = 0

    @classmethod
    def for_can(cls) -> "SessionLimits":
        return cls(max_cto=8, max_dto=8, max_odt_entry_size=7)

    @classmethod
    def for_ethernet(cls) -> "SessionLimits":
        return cls(max_cto=255, max_dto=1468)  # 1500-byte MTU - IP/UDP - 4-byte XCP header


def _id_texts(a2l_text: str) -> dict[int, bytes]:
    """GET_ID answers: 0 ASCII name, 1 A2L name, 2 A2L file name, 4 the A2L itself."""
    return {
        0: b"coldphase simulated ECU",
        1: A2L_NAME.encode(),
        2: f"{A2L_NAME}.a2l".encode(),
        4: a2l_text.encode("latin-1"),
    }


EPK = EPK_TEXT.encode("latin-1")  # served read-only at EPK_ADDRESS, as the A2L's ADDR_EPK says


class ProtocolSession:
    """State of one master's session: connection, MTA and DAQ lists."""

    def __init__(self, memory: EcuMemory, a2l_text: str, clock: EcuClock, limits: SessionLimits,
                 events: tuple[EventSpec, ...] = EVENTS, calibration: CalibrationPages | None = None) -> None:
        self.memory = memory
        self.protection = SeedKeyLock(limits.locked)
        self.calibration = calibration if calibration is not None else CalibrationPages()
        self.clock = clock
        self.limits = limits
        self.events = events
        self.connected = False
        self.lock = threading.Lock()  # commands (transport thread) vs sampling (simulator thread)
        self.daq = DaqEngine(
            DaqLimits(limits.max_daq, limits.max_dto, limits.max_odt_entry_size, n_events=len(events)),
            memory.contains,
        )
        self._ids = _id_texts(a2l_text)
        self.mta_address = 0
        self._mta_blob: bytes | None = None  # set by GET_ID / GET_DAQ_EVENT_INFO: UPLOAD reads it
        self._handlers: dict[int, Callable[[bytes], list[bytes]]] = {
            CONNECT: self._connect, DISCONNECT: self._disconnect, GET_STATUS: self._get_status,
            SYNCH: self._synch, GET_COMM_MODE_INFO: self._get_comm_mode_info, GET_ID: self._get_id,
            SET_MTA: self._set_mta, UPLOAD: self._upload, SHORT_UPLOAD: self._short_upload,
            SET_DAQ_PTR: self._set_daq_ptr, WRITE_DAQ: self._write_daq,
            SET_DAQ_LIST_MODE: self._set_daq_list_mode, START_STOP_DAQ_LIST: self._start_stop_daq_list,
            START_STOP_SYNCH: self._start_stop_synch, GET_DAQ_CLOCK: self._get_daq_clock,
            GET_DAQ_PROCESSOR_INFO: self._get_daq_processor_info,
            GET_DAQ_RESOLUTION_INFO: self._get_daq_resolution_info,
            GET_DAQ_EVENT_INFO: self._get_daq_event_info, FREE_DAQ: self._free_daq,
            ALLOC_DAQ: self._alloc_daq, ALLOC_ODT: self._alloc_odt, ALLOC_ODT_ENTRY: self._alloc_odt_entry,
            GET_SEED: self._get_seed, UNLOCK: self._unlock,
            **CalCommands(self, self.calibration).handlers(),
        }
        # commands of a resource that seed & key may lock (GET_STATUS says which are)
        self._resource_of = {**dict.fromkeys(DAQ_RESOURCE_COMMANDS, RESOURCE_DAQ),
                             **dict.fromkeys(CAL_RESOURCE_COMMANDS, RESOURCE_CAL_PAG)}

    # ---- entry points --------------------------------------------------------------
    def handle(self, packet: bytes) -> list[bytes]:
        """Response packets (RES or ERR, several for a block-mode UPLOAD); none while disconnected."""
        if not packet:
            return []
        command = packet[0]
        with self.lock:
            if not self.connected and command != CONNECT:
                return []
            handler = None if command in self.limits.lacks else self._handlers.get(command)
            if handler is None:
                return [bytes((PID_ERR, ERR_CMD_UNKNOWN))]
            try:
                if command in self._resource_of:
                    self.protection.check(self._resource_of[command])
                return handler(packet)
            except XcpCommandError as error:
                if command == UNLOCK:  # a wrong key ends the session (ASAM: back to the disconnected state)
                    self.daq.free()
                    self.connected = False
                return [bytes((PID_ERR, error.code))]

    def sample(self, event: int, ecu_ticks: int) -> list[bytes]:
        """DTOs for one occurrence of ``event``; empty unless a list on it is running."""
        with self.lock:
            if not self.connected or not self.daq.running:
                return []
            address, length = self.daq.span
            snapshot = self.memory.read(address, length) if length else b""
            return self.daq.sample(event, snapshot, ecu_ticks)

    def reset(self) -> list[bytes]:
        """ECU reset: connection and DAQ configuration are gone; returns the EV_SESSION_TERMINATED
        a connected master is told (a controlled reset; a power cut would tell nothing)."""
        with self.lock:
            was_connected, self.connected = self.connected, False
            self.daq.free()
            self._mta_blob = None
        return [EV_SESSION_TERMINATED] if was_connected else []

    # ---- helpers -------------------------------------------------------------------
    @staticmethod
    def args(packet: bytes, fmt: str) -> tuple:
        """Parameters after the command byte, Intel order; a short packet is ERR_CMD_SYNTAX."""
        try:
            return struct.unpack_from("<" + fmt, packet, 1)
        except struct.error:
            raise XcpCommandError(ERR_CMD_SYNTAX, "packet too short") from None

    @staticmethod
    def ok(payload: bytes = b"") -> list[bytes]:
        return [bytes((PID_RES,)) + payload]

    def _read(self, address: int, length: int) -> bytes:
        if self._mta_blob is not None:
            chunk = self._mta_blob[address:address + length]
            if len(chunk) < length:
                raise XcpCommandError(ERR_OUT_OF_RANGE, "upload past the end of the identification")
            return chunk
        if self.calibration.contains(address, length):
            return self.calibration.read(address, length)
        if EPK_ADDRESS <= address and address + length <= EPK_ADDRESS + len(EPK):
            return EPK[address - EPK_ADDRESS:address - EPK_ADDRESS + length]
        try:
            return self.memory.read(address, length)
        except IndexError:
            raise XcpCommandError(ERR_ACCESS_DENIED, f"0x{address:08X}+{length} outside the ECU's memory") from None

    def set_address(self, address: int) -> None:
        """The MTA on ECU memory (not on a GET_ID text)."""
        self._mta_blob, self.mta_address = None, address

    def checksum_ram(self, address: int, length: int) -> int:
        """XCP_CRC_32 over the measurement RAM (BUILD_CHECKSUM outside the calibration segment)."""
        return zlib.crc32(self._read(address, length)) & 0xFFFF_FFFF

    @staticmethod
    def check_extension(ext: int) -> None:
        if ext != 0:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"address extension {ext}")

    # ---- standard commands ---------------------------------------------------------
    def _connect(self, packet: bytes) -> list[bytes]:
        self.args(packet, "B")  # mode: normal or user-defined, both accepted
        self.connected = True
        self.protection.connect()
        comm_mode = COMM_MODE_OPTIONAL | COMM_MODE_SLAVE_BLOCK | self.limits.address_granularity << 1  # Intel
        return self.ok(struct.pack("<BBBHBB", RESOURCE_CAL_PAG | RESOURCE_DAQ, comm_mode, self.limits.max_cto,
                                    self.limits.max_dto, XCP_VERSION, XCP_VERSION))

    def _disconnect(self, packet: bytes) -> list[bytes]:
        self.daq.free()
        self.connected = False
        return self.ok()

    def _get_status(self, packet: bytes) -> list[bytes]:
        status = SESSION_DAQ_RUNNING if self.daq.running else 0
        return self.ok(struct.pack("<BBBH", status, self.protection.status, 0, 0))

    def _get_seed(self, packet: bytes) -> list[bytes]:
        mode, resource = self.args(packet, "BB")
        return self.ok(self.protection.get_seed(mode, resource))

    def _unlock(self, packet: bytes) -> list[bytes]:
        (length,) = self.args(packet, "B")
        return self.ok(self.protection.unlock(length, packet[2:]))

    def _synch(self, packet: bytes) -> list[bytes]:
        return [bytes((PID_ERR, ERR_CMD_SYNCH))]  # the standard's answer to SYNCH

    def _get_comm_mode_info(self, packet: bytes) -> list[bytes]:
        # master block mode (DOWNLOAD_NEXT) with MAX_BS packets, MIN_ST 0, no interleaving; driver 1.0
        return self.ok(struct.pack("<BBBBBBB", 0, COMM_OPTIONAL_MASTER_BLOCK, 0, MAX_BS, 0, 0, 0x10))

    def _get_id(self, packet: bytes) -> list[bytes]:
        (kind,) = self.args(packet, "B")
        text = self._ids.get(kind)
        if text is None:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"GET_ID type {kind}")
        self._mta_blob, self.mta_address = text, 0
        return self.ok(struct.pack("<BBBI", 0, 0, 0, len(text)))  # mode 0: UPLOAD it from the MTA

    def _set_mta(self, packet: bytes) -> list[bytes]:
        _, _, ext, address = self.args(packet, "BBBI")
        self.check_extension(ext)
        self._mta_blob, self.mta_address = None, address
        return self.ok()

    def _upload(self, packet: bytes) -> list[bytes]:
        (length,) = self.args(packet, "B")
        if length == 0:
            raise XcpCommandError(ERR_OUT_OF_RANGE, "UPLOAD of 0 bytes")
        data = self._read(self.mta_address, length)
        self.mta_address += length
        step = self.limits.max_cto - 1  # slave block mode: several RES packets
        return [bytes((PID_RES,)) + data[i:i + step] for i in range(0, length, step)]

    def _short_upload(self, packet: bytes) -> list[bytes]:
        length, _, ext, address = self.args(packet, "BBBI")
        if not 1 <= length <= self.limits.max_cto - 1:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"SHORT_UPLOAD of {length} bytes")
        self.check_extension(ext)
        self._mta_blob = None
        data = self._read(address, length)
        self.mta_address = address + length
        return self.ok(data)

    # ---- DAQ -----------------------------------------------------------------------
    def _set_daq_ptr(self, packet: bytes) -> list[bytes]:
        _, daq, odt, entry = self.args(packet, "BHBB")
        self.daq.set_daq_ptr(daq, odt, entry)
        return self.ok()

    def _write_daq(self, packet: bytes) -> list[bytes]:
        bit_offset, size, ext, address = self.args(packet, "BBBI")
        self.daq.write_daq(bit_offset, size, ext, address)
        return self.ok()

    def _set_daq_list_mode(self, packet: bytes) -> list[bytes]:
        mode, daq, event, prescaler, priority = self.args(packet, "BHHBB")
        self.daq.set_mode(daq, mode, event, prescaler, priority)
        return self.ok()

    def _start_stop_daq_list(self, packet: bytes) -> list[bytes]:
        mode, daq = self.args(packet, "BH")
        return self.ok(bytes((self.daq.start_stop_list(mode, daq),)))

    def _start_stop_synch(self, packet: bytes) -> list[bytes]:
        (mode,) = self.args(packet, "B")
        self.daq.start_stop_synch(mode)
        return self.ok()

    def _get_daq_clock(self, packet: bytes) -> list[bytes]:
        # legacy layout: reserved, trigger info, payload format, 4-byte timestamp
        return self.ok(struct.pack("<BBBI", 0, 0, 0, self.clock.now_ticks() & 0xFFFF_FFFF))

    def _get_daq_processor_info(self, packet: bytes) -> list[bytes]:
        key_byte = 0x00  # absolute ODT number, free address extension, default optimisation
        max_daq = len(self.daq.lists) if self.limits.max_daq_counts_allocated else self.limits.max_daq
        return self.ok(struct.pack("<BHHBB", DAQ_PROPERTIES, max_daq, len(self.events), 0, key_byte))

    def _get_daq_resolution_info(self, packet: bytes) -> list[bytes]:
        return self.ok(struct.pack("<BBBBBH", 1, self.limits.max_odt_entry_size, 1, 0, TIMESTAMP_MODE, 1))

    def _get_daq_event_info(self, packet: bytes) -> list[bytes]:
        _, channel = self.args(packet, "BH")
        if not 0 <= channel < len(self.events):
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"no event channel {channel}")
        event = self.events[channel]
        name = event.name.encode()
        self._mta_blob, self.mta_address = name, 0
        return self.ok(struct.pack("<BBBBBB", EVENT_PROPERTIES, 0xFF, len(name), event.cycle,
                                    event.unit_code, event.priority))

    def _free_daq(self, packet: bytes) -> list[bytes]:
        self.daq.free()
        return self.ok()

    def _alloc_daq(self, packet: bytes) -> list[bytes]:
        _, count = self.args(packet, "BH")
        self.daq.alloc_daq(count)
        return self.ok()

    def _alloc_odt(self, packet: bytes) -> list[bytes]:
        _, daq, count = self.args(packet, "BHB")
        self.daq.alloc_odt(daq, count)
        return self.ok()

    def _alloc_odt_entry(self, packet: bytes) -> list[bytes]:
        _, daq, odt, count = self.args(packet, "BHBB")
        self.daq.alloc_odt_entry(daq, odt, count)
        return self.ok()
