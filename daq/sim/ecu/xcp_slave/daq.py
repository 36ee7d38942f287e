"""Dynamic DAQ configuration of the simulated ECU and the packing of its DTOs.

Follows the XCP 1.x protocol layer (ASAM MCD-1 XCP, part 2, "dynamic DAQ
configuration"): FREE_DAQ -> ALLOC_DAQ -> ALLOC_ODT -> ALLOC_ODT_ENTRY, then
SET_DAQ_PTR / WRITE_DAQ, SET_DAQ_LIST_MODE and START_STOP_*. Identification field:
absolute ODT number (one PID byte). Timestamps are fixed: the first ODT of every
sample carries a 4-byte ECU timestamp right after the PID.

Packing is precompiled when a list starts: each ODT becomes one numpy index array
into a snapshot of the sampled memory range, so one event costs one memory read and
one fancy-index per ODT, not one Python call per entry.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from daq.sim.ecu.xcp_slave.errors import (
    ERR_ACCESS_DENIED,
    ERR_DAQ_ACTIVE,
    ERR_DAQ_CONFIG,
    ERR_MEMORY_OVERFLOW,
    ERR_OUT_OF_RANGE,
    ERR_SEQUENCE,
    XcpCommandError,
)

TIMESTAMP_SIZE = 4
MAX_PID = 0xFB  # 0xFC..0xFF are SERV, EV, ERR, RES

# SET_DAQ_LIST_MODE mode bits
MODE_ALTERNATING = 0x01
MODE_DIRECTION_STIM = 0x02
MODE_TIMESTAMP = 0x10
MODE_PID_OFF = 0x20


class AllocState(IntEnum):
    """Where the dynamic allocation sequence stands (spec: violations are ERR_SEQUENCE)."""

    FREED = 0
    DAQ_ALLOCATED = 1
    ODT_ALLOCATED = 2
    ENTRY_ALLOCATED = 3


@dataclass
class OdtEntry:
    address: int = 0
    size: int = 0  # 0: not written yet


@dataclass
class DaqListState:
    odts: list[list[OdtEntry]] = field(default_factory=list)
    mode: int = 0
    event: int | None = None
    prescaler: int = 1
    priority: int = 0
    selected: bool = False
    running: bool = False
    first_pid: int = 0
    prescaler_count: int = 0
    compiled: list[np.ndarray] = field(default_factory=list)  # per ODT: indices into the snapshot


@dataclass(frozen=True)
class DaqLimits:
    """What the ECU can hold, as GET_DAQ_PROCESSOR_INFO / GET_DAQ_RESOLUTION_INFO report it."""

    max_daq: int  # DAQ lists that ALLOC_DAQ may create
    max_dto: int  # bytes per DTO, PID included
    max_odt_entry_size: int
    max_entries_total: int = 512  # the ECU's DAQ RAM, in ODT entries
    n_events: int = 2


class DaqEngine:
    """The DAQ lists of one XCP session: configuration commands and sampling."""

    def __init__(self, limits: DaqLimits, memory_contains) -> None:
        self.limits = limits
        self._contains = memory_contains  # (address, size) -> bool: what the ECU can sample
        self.lists: list[DaqListState] = []
        self.state = AllocState.FREED
        self._ptr: tuple[int, int, int] | None = None
        self._span: tuple[int, int] = (0, 0)  # (address, length) sampled per event

    # ---- configuration -------------------------------------------------------------
    @property
    def running(self) -> bool:
        return any(d.running for d in self.lists)

    def free(self) -> None:
        self.lists = []
        self.state = AllocState.FREED
        self._ptr = None

    def _require_stopped(self) -> None:
        if self.running:
            raise XcpCommandError(ERR_DAQ_ACTIVE, "DAQ is running")

    def _list(self, number: int) -> DaqListState:
        if not 0 <= number < len(self.lists):
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"no DAQ list {number}")
        return self.lists[number]

    def alloc_daq(self, count: int) -> None:
        self._require_stopped()
        if self.state != AllocState.FREED:
            raise XcpCommandError(ERR_SEQUENCE, "ALLOC_DAQ must follow FREE_DAQ")
        if count > self.limits.max_daq:
            raise XcpCommandError(ERR_MEMORY_OVERFLOW, f"{count} DAQ lists > MAX_DAQ {self.limits.max_daq}")
        self.lists = [DaqListState() for _ in range(count)]
        self.state = AllocState.DAQ_ALLOCATED

    def alloc_odt(self, daq: int, count: int) -> None:
        self._require_stopped()
        if self.state not in (AllocState.DAQ_ALLOCATED, AllocState.ODT_ALLOCATED):
            raise XcpCommandError(ERR_SEQUENCE, "ALLOC_ODT must follow ALLOC_DAQ")
        target = self._list(daq)
        if target.odts:
            raise XcpCommandError(ERR_SEQUENCE, f"ODTs of DAQ list {daq} already allocated")
        total = sum(len(d.odts) for d in self.lists) + count
        if total > MAX_PID + 1:
            raise XcpCommandError(ERR_MEMORY_OVERFLOW, f"{total} ODTs exceed the PID range")
        target.odts = [[] for _ in range(count)]
        self.state = AllocState.ODT_ALLOCATED

    def alloc_odt_entry(self, daq: int, odt: int, count: int) -> None:
        self._require_stopped()
        if self.state not in (AllocState.ODT_ALLOCATED, AllocState.ENTRY_ALLOCATED):
            raise XcpCommandError(ERR_SEQUENCE, "ALLOC_ODT_ENTRY must follow ALLOC_ODT")
        target = self._list(daq)
        if not 0 <= odt < len(target.odts):
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"no ODT {odt} in DAQ list {daq}")
        if target.odts[odt]:
            raise XcpCommandError(ERR_SEQUENCE, f"entries of ODT {odt} already allocated")
        total = sum(len(o) for d in self.lists for o in d.odts) + count
        if total > self.limits.max_entries_total:
            raise XcpCommandError(ERR_MEMORY_OVERFLOW, f"{total} ODT entries exceed the DAQ memory")
        target.odts[odt] = [OdtEntry() for _ in range(count)]
        self.state = AllocState.ENTRY_ALLOCATED

    def set_daq_ptr(self, daq: int, odt: int, entry: int) -> None:
        target = self._list(daq)
        if target.running:
            raise XcpCommandError(ERR_DAQ_ACTIVE, f"DAQ list {daq} is running")
        if not 0 <= odt < len(target.odts) or not 0 <= entry < len(target.odts[odt]):
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"no entry {entry} in ODT {odt} of DAQ list {daq}")
        self._ptr = (daq, odt, entry)

    def write_daq(self, bit_offset: int, size: int, ext: int, address: int) -> None:
        if self._ptr is None:
            raise XcpCommandError(ERR_SEQUENCE, "WRITE_DAQ without SET_DAQ_PTR")
        daq, odt, entry = self._ptr
        entries = self.lists[daq].odts[odt]
        if entry >= len(entries):
            raise XcpCommandError(ERR_OUT_OF_RANGE, "DAQ pointer past the last entry of the ODT")
        if bit_offset != 0xFF or ext != 0:
            raise XcpCommandError(ERR_OUT_OF_RANGE, "bit-wise entries and address extensions are not supported")
        if not 1 <= size <= self.limits.max_odt_entry_size:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"entry size {size} > MAX_ODT_ENTRY_SIZE_DAQ")
        if not self._contains(address, size):
            raise XcpCommandError(ERR_ACCESS_DENIED, f"0x{address:08X}+{size} is outside the ECU RAM")
        capacity = self.limits.max_dto - 1 - (TIMESTAMP_SIZE if odt == 0 else 0)
        used = sum(e.size for i, e in enumerate(entries) if i != entry)
        if used + size > capacity:
            raise XcpCommandError(ERR_DAQ_CONFIG, f"ODT {odt} would hold {used + size} bytes > {capacity}")
        entries[entry] = OdtEntry(address, size)
        self._ptr = (daq, odt, entry + 1)  # WRITE_DAQ post-increments the pointer

    def set_mode(self, daq: int, mode: int, event: int, prescaler: int, priority: int) -> None:
        target = self._list(daq)
        if target.running:
            raise XcpCommandError(ERR_DAQ_ACTIVE, f"DAQ list {daq} is running")
        if mode & (MODE_ALTERNATING | MODE_DIRECTION_STIM | MODE_PID_OFF):
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"mode 0x{mode:02X}: only DAQ with timestamps is supported")
        if not 0 <= event < self.limits.n_events:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"no event channel {event}")
        if prescaler < 1:
            raise XcpCommandError(ERR_OUT_OF_RANGE, "prescaler must be at least 1")
        target.mode, target.event, target.prescaler, target.priority = mode, event, prescaler, priority

    def start_stop_list(self, mode: int, daq: int) -> int:
        """mode 0 stop, 1 start, 2 select; returns the list's FIRST_PID."""
        if mode > 2:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"START_STOP_DAQ_LIST mode {mode}")
        target = self._list(daq)
        target.first_pid = sum(len(d.odts) for d in self.lists[:daq])
        if mode == 0:
            target.running = target.selected = False
        else:
            self._check_configured(daq, target)
            if mode == 1:
                self._start([target])
            else:
                target.selected = True
        return target.first_pid

    def start_stop_synch(self, mode: int) -> None:
        """mode 0 stop all, 1 start selected, 2 stop selected."""
        if mode == 0:
            for d in self.lists:
                d.running = d.selected = False
        elif mode == 1:
            self._start([d for d in self.lists if d.selected])
        elif mode == 2:
            for d in self.lists:
                if d.selected:
                    d.running = d.selected = False
        else:
            raise XcpCommandError(ERR_OUT_OF_RANGE, f"START_STOP_SYNCH mode {mode}")

    def _check_configured(self, number: int, target: DaqListState) -> None:
        if target.event is None or not target.odts:
            raise XcpCommandError(ERR_DAQ_CONFIG, f"DAQ list {number} has no ODTs or no event")

    def _start(self, lists: list[DaqListState]) -> None:
        for target in lists:
            target.running, target.selected, target.prescaler_count = True, False, 0
        self._compile()

    def _compile(self) -> None:
        """Index arrays into one snapshot spanning every running entry."""
        entries = [e for d in self.lists if d.running for o in d.odts for e in o if e.size]
        if not entries:
            self._span = (0, 0)
            return
        low = min(e.address for e in entries)
        high = max(e.address + e.size for e in entries)
        self._span = (low, high - low)
        for d in self.lists:
            if d.running:
                d.compiled = [
                    np.concatenate([np.arange(e.address - low, e.address - low + e.size) for e in odt if e.size])
                    if any(e.size for e in odt) else np.empty(0, np.intp)
                    for odt in d.odts
                ]

    # ---- sampling ------------------------------------------------------------------
    @property
    def span(self) -> tuple[int, int]:
        return self._span

    def sample(self, event: int, snapshot: bytes, timestamp_ticks: int) -> list[bytes]:
        """DTOs of every running list on ``event``, from one consistent memory snapshot."""
        image = np.frombuffer(snapshot, np.uint8)
        stamp = struct.pack("<I", timestamp_ticks & 0xFFFF_FFFF)
        packets: list[bytes] = []
        for d in self.lists:
            if not d.running or d.event != event:
                continue
            d.prescaler_count += 1
            if d.prescaler_count < d.prescaler:
                continue
            d.prescaler_count = 0
            for odt, index in enumerate(d.compiled):
                head = bytes((d.first_pid + odt,)) + (stamp if odt == 0 else b"")
                packets.append(head + image[index].tobytes())
        return packets
