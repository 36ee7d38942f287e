"""Every other python-can backend (pcan, kvaser, vector, slcan, virtual, ...): ``bus.recv()``.

Vendor drivers hand frames over only through their own libraries, so here python-can's
``recv`` is the receive path; its ``can.Message`` objects live only until the batch is
turned into columns. The timestamps are the interface's, as python-can reports them
(the adapter's hardware clock mapped onto the host's by the driver where it has one), or, from a
backend that hands over the adapter's own clock, that clock mapped onto the host's here
(``interface_clock``).
"""

from __future__ import annotations

import time

import can
import numpy as np

from coldphase.records import (DLC_TO_LENGTH, FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE,
                         FLAG_RX, FrameBatch)
from daq.sources.can.bus import BusConfig, open_bus
from daq.sources.can.interface_clock import INTERFACE, InterfaceClock
from daq.sources.can.receiver import BusGone, payload_table

MAX_BATCH = 20_000


class PythonCanReceiver:
    def __init__(self, config: BusConfig, channel_index: int) -> None:
        self.description = config.describe()
        self.channel_index = channel_index
        self.timestamps = INTERFACE
        self.dropped = 0
        self._clock = InterfaceClock()
        self._bus = open_bus(config)

    def read(self, wait_s: float) -> FrameBatch | None:
        messages: list[can.Message] = []
        read_ns: list[int] = []
        deadline = time.monotonic() + wait_s
        try:
            while len(messages) < MAX_BATCH:
                left = deadline - time.monotonic()
                message = self._bus.recv(max(left, 0.0))
                if message is None:
                    break
                messages.append(message)
                read_ns.append(time.time_ns())
        except (can.CanError, OSError) as error:
            if not messages:
                raise BusGone(str(error).strip() or type(error).__name__) from None
        if not messages:
            return None
        frames = messages_to_frames(messages, self.channel_index)
        frames.timestamp_ns = self._clock.on_host_clock(frames.timestamp_ns, np.array(read_ns, np.int64))
        self.timestamps = self._clock.kind or INTERFACE
        return frames

    def close(self) -> None:
        self._bus.shutdown()


def messages_to_frames(messages: list[can.Message], channel_index: int) -> FrameBatch:
    n = len(messages)
    stamps = np.fromiter((round(m.timestamp * 1e9) for m in messages), np.int64, n)  # 0: the backend gave none
    fd = np.fromiter((m.is_fd for m in messages), bool, n)
    flags = np.fromiter(
        ((m.is_extended_id and FLAG_EXTENDED) | (m.is_remote_frame and FLAG_REMOTE)
         | (m.is_error_frame and FLAG_ERROR) | (m.is_fd and FLAG_FD) | (m.bitrate_switch and FLAG_BRS)
         | (m.error_state_indicator and FLAG_ESI) | (m.is_rx and FLAG_RX) for m in messages), np.uint8, n)
    data = payload_table([bytes(m.data) for m in messages], bool(fd.any()))
    dlc_bytes = np.fromiter((m.dlc for m in messages), np.int64, n)
    dlc = np.where(fd, np.searchsorted(DLC_TO_LENGTH, np.minimum(dlc_bytes, 64)), np.minimum(dlc_bytes, 15))
    ids = np.fromiter((m.arbitration_id for m in messages), np.int64, n) & 0x1FFFFFFF
    return FrameBatch(stamps, np.full(n, channel_index, np.uint8), ids.astype(np.uint32), flags,
                      dlc.astype(np.uint8), data)
