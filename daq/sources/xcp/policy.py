"""A pyxcp DAQ policy that collects decoded samples and the raw DTOs, with absolute times.

pyxcp's ``DaqOnlinePolicy`` decodes DTOs into samples (values in ``DaqList.headers``
order, i.e. pyxcp's optimised ODT order, not the order given) and calls
``on_daq_list``, but it rebases both timestamps to the first sample of each list
(``DaqTimeTracker`` in recorder/unfolder.hpp) and maps an unknown PID to list 0.
The recorder needs absolute receive times and ECU times, and the raw packets for
the file, so ``feed`` (called per packet by pyxcp's transport thread) is overridden:
it drops packets of no configured ODT, reads the ECU timestamp of every first ODT
itself (unwrapping the 1/2/4-byte counter), keeps the packet, then lets pyxcp decode.
``on_daq_list`` runs inside that call, so the sample gets this packet's times.
"""

from __future__ import annotations

import logging
import struct
import threading
import time
from typing import Any

import numpy as np
from pyxcp.daq_stim import DaqList, DaqOnlinePolicy
from pyxcp.transport.base import FrameCategory

from coldphase.records import XcpDaqBatch
from daq.sources.xcp.packet_counter import PacketCounter

# what the slave sent (pyxcp also feeds the commands it sends, with its own counter, and its timeouts)
_RECEIVED = (FrameCategory.RESPONSE, FrameCategory.EVENT, FrameCategory.SERV, FrameCategory.DAQ)
EV_SESSION_TERMINATED = b"\x07"  # event code after the EV PID 0xFD: the slave ended the session
_ID_LAYOUT = {  # identification field -> (size, DAQ list number format after the ODT byte, offset)
    "IDF_ABS_ODT_NUMBER": (1, None, 0),
    "IDF_REL_ODT_NUMBER_ABS_DAQ_LIST_NUMBER_BYTE": (2, "B", 1),
    "IDF_REL_ODT_NUMBER_ABS_DAQ_LIST_NUMBER_WORD": (3, "H", 1),
    "IDF_REL_ODT_NUMBER_ABS_DAQ_LIST_NUMBER_WORD_ALIGNED": (4, "H", 2),
}


class CollectingPolicy(DaqOnlinePolicy):
    """Buffers samples per DAQ list and raw packets until the source drains them."""

    def __init__(self, daq_lists: list[DaqList], logger: logging.Logger) -> None:
        super().__init__(daq_lists, logger=logger)
        # pyxcp reads self.pid_off in setup() but sets it only when it found a global
        # pyxcp application (a config file); we build our configuration in code.
        self.pid_off = False
        self._lock = threading.Lock()
        self._rows: list[list[tuple[int, int, Any]]] = [[] for _ in daq_lists]
        self._raw: list[tuple[int, int, int, bytes]] = []
        self._pids: dict[int, tuple[int, int]] = {}
        self.armed = False
        self.session_terminated = False
        self.unknown_packets = 0
        self.packets = PacketCounter()  # DTOs the slave or the network dropped, by the transport counter
        self.last_packet_monotonic = time.monotonic()

    def arm(self) -> None:
        """After pyxcp's setup(): learn the PID layout and timestamp format it negotiated."""
        id_field = str(self.daq_info["processor"]["keyByte"]["identificationField"])
        self._id_size, list_code, self._list_offset = _ID_LAYOUT[id_field]
        self._min_daq = int(self.min_daq)
        order = "<" if self.xcp_master.slaveProperties.byteOrder == "INTEL" else ">"
        self._list_fmt = order + list_code if list_code else None
        if self._list_fmt is None:
            for index, (daq_list, first_pid) in enumerate(zip(self.daq_lists, self.first_pids())):
                for odt in range(daq_list.odt_count):
                    self._pids[first_pid + odt] = (index, odt)
        ts_code = {1: "B", 2: "H", 4: "I"}.get(self.ts_size) if self.supports_timestampes else None
        self._ts_format = order + ts_code if ts_code else None
        self._ts_ns = float(self.ts_scale_factor)
        self._ts_modulus = 1 << (8 * self.ts_size) if self._ts_format else 0
        self._ts_prev = [-1] * len(self.daq_lists)
        self._ts_wraps = [0] * len(self.daq_lists)
        self._ecu_ns = [0] * len(self.daq_lists)
        self._host_ns = 0
        self.last_packet_monotonic = time.monotonic()
        self.armed = True

    @property
    def has_ecu_timestamps(self) -> bool:
        return bool(self._ts_format)

    @property
    def can_place_clock_reads(self) -> bool:
        """A GET_DAQ_CLOCK read can be put on the DTOs' time line: they carry 4-byte timestamps (a 1- or
        2-byte counter wraps within ms, between a read and the packets around it) and one has come."""
        return self.armed and bool(self._ts_format) and self._ts_modulus >= 1 << 32 and max(self._ts_prev) >= 0

    def ecu_ns_of_clock(self, ticks: int) -> int | None:
        """A GET_DAQ_CLOCK value on the DTOs' unwrapped ECU time: the wrap nearest the newest sample's."""
        if not self.can_place_clock_reads:
            return None
        with self._lock:
            newest = max(self._ecu_ns)
        wrap_ns = self._ts_modulus * self._ts_ns
        value = (ticks % self._ts_modulus) * self._ts_ns
        return int(value + round((newest - value) / wrap_ns) * wrap_ns)

    def _identify(self, packet: bytes) -> tuple[int, int] | None:
        if len(packet) < self._id_size:
            return None
        if self._list_fmt is None:
            return self._pids.get(packet[0])
        (number,) = struct.unpack_from(self._list_fmt, packet, self._list_offset)
        index = number - self._min_daq
        if not 0 <= index < len(self.daq_lists) or packet[0] >= self.daq_lists[index].odt_count:
            return None
        return index, packet[0]

    def feed(self, category: Any, counter: int, timestamp: int, payload: Any) -> None:
        if category in _RECEIVED:
            self.packets.feed(counter)
        if category == FrameCategory.EVENT and bytes(payload[1:2]) == EV_SESSION_TERMINATED:
            self.session_terminated = True  # pyxcp only logs it; the source reconnects at once
            return
        if category != FrameCategory.DAQ or not self.armed:
            return
        packet = bytes(payload)
        ident = self._identify(packet)
        if ident is None:
            self.unknown_packets += 1  # a stale session's DTO or noise: pyxcp would file it under list 0
            return
        index, odt = ident
        # Receive time: now, not pyxcp's ``timestamp``, which XCP on TCP takes before recv()
        # and so gives every packet of a chunk that came in while the listener thread waited
        # for the GIL a time before it was even sent (seen: 21 ms early), breaking the clock
        # fit's "delay >= 0". Now is never early; its extra delay is what the fit filters.
        received = time.time_ns()
        with self._lock:
            self.last_packet_monotonic = time.monotonic()
            self._host_ns = received
            if odt == 0:
                self._ecu_ns[index] = self._ecu_time(index, packet, received)
            self._raw.append((received, self._ecu_ns[index], index + self._min_daq, packet))
            super().feed(category, counter, timestamp, packet)

    def _ecu_time(self, index: int, packet: bytes, host_ns: int) -> int:
        if not self._ts_format:
            return host_ns  # a slave without timestamps: the receive time is all we have
        (raw,) = struct.unpack_from(self._ts_format, packet, self._id_size)
        if raw < self._ts_prev[index]:
            self._ts_wraps[index] += 1
        self._ts_prev[index] = raw
        return int((raw + self._ts_wraps[index] * self._ts_modulus) * self._ts_ns)

    def on_daq_list(self, daq_list: int, timestamp0: int, timestamp1: int, payload: list) -> None:
        # timestamp0/1 are rebased by pyxcp (see module docstring): use the packet's own.
        self._rows[daq_list].append((self._host_ns, self._ecu_ns[daq_list], payload))

    def drain(self) -> tuple[list[list[tuple[int, int, Any]]], XcpDaqBatch]:
        """Everything collected since the last drain: samples per list and the raw packets."""
        with self._lock:
            rows, self._rows = self._rows, [[] for _ in self.daq_lists]
            raw, self._raw = self._raw, []
        return rows, raw_batch(raw)


def raw_batch(raw: list[tuple[int, int, int, bytes]]) -> XcpDaqBatch:
    packets = [r[3] for r in raw]
    return XcpDaqBatch(
        timestamp_ns=np.array([r[0] for r in raw], np.int64),
        ecu_time_ns=np.array([r[1] for r in raw], np.int64),
        daq_list=np.array([r[2] for r in raw], np.uint16),
        length=np.array([len(p) for p in packets], np.uint16),
        data=np.frombuffer(b"".join(packets), np.uint8).copy(),
    )
