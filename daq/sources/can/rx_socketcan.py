"""SocketCAN: python-can opens the raw CAN socket, we read it directly with the kernel's stamps.

python-can applies its configuration to the socket (filters, FD, error frames,
loopback); its ``recv()`` is bypassed (see ``socket_drain``). Receive times come from
SO_TIMESTAMPING: the interface's hardware stamp where the driver gives one in the
system clock's domain, else the kernel's software stamp taken when the frame came in.
"""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

import numpy as np

from coldphase.errors import DeviceError
from coldphase.records import (DLC_TO_LENGTH, FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE,
                         FLAG_RX, FrameBatch)
from daq.sources.can.bus import BusConfig, open_bus
from daq.sources.can.receiver import OTHER_CLOCK_NS
from daq.sources.can.socket_drain import (SO_TIMESTAMPING, SO_TIMESTAMPNS, Drain, enlarge_receive_buffer,
                                      split_ancillary)

CAN_MTU, CANFD_MTU = 16, 72  # sizeof(struct can_frame), sizeof(struct canfd_frame)
CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG = 0x80000000, 0x40000000, 0x20000000
CANFD_BRS, CANFD_ESI = 0x01, 0x02
# SOF_TIMESTAMPING_*: generate rx stamps in hardware and software, report both.
_TIMESTAMPING = (1 << 2) | (1 << 3) | (1 << 4) | (1 << 6)
_STAMP_BYTES = 48  # 3 x struct timespec: software, (legacy), raw hardware
RECEIVE_BUFFER = 16 << 20

_HEAD = [("can_id", "<u4"), ("len", "u1"), ("flags", "u1"), ("res0", "u1"), ("len8_dlc", "u1")]
_CLASSIC = np.dtype(_HEAD + [("data", "u1", (8,))])
_FD = np.dtype(_HEAD + [("data", "u1", (64,))])
_PAD = bytes(CANFD_MTU - CAN_MTU)


class SocketcanReceiver:
    def __init__(self, config: BusConfig, channel_index: int) -> None:
        self.description = config.describe()
        self.channel_index = channel_index
        self.timestamps = "kernel"
        self.dropped = 0
        self._bus = open_bus(config)
        try:
            if not _is_up(str(config.channel)):  # bound fine, but no frame will come: not "back" yet
                raise DeviceError(f"cannot open {self.description}: the interface is down "
                                  f"(ip link set {config.channel} up)")
            self._sock = socket.socket(fileno=os.dup(self._bus.fileno()))
            self._sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 0)  # python-can's; one stamp is enough
            self._sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPING, _TIMESTAMPING)
            self.receive_buffer = enlarge_receive_buffer(self._sock, RECEIVE_BUFFER)
            self._drain = Drain(self._sock, CANFD_MTU, socket.CMSG_SPACE(_STAMP_BYTES) + socket.CMSG_SPACE(4))
        except (OSError, DeviceError):
            self._bus.shutdown()
            raise

    def read(self, wait_s: float) -> FrameBatch | None:
        datas, ancs = self._drain.collect(wait_s)
        if not datas:
            return None
        stamps, drops = split_ancillary(ancs, SO_TIMESTAMPING, _STAMP_BYTES)
        if drops is not None:
            self.dropped = drops
        batch, source = parse_frames(datas, stamps, self.channel_index)
        if source != "kernel":
            self.timestamps = source
        return batch

    def close(self) -> None:
        self._sock.close()
        self._bus.shutdown()


def _is_up(interface: str) -> bool:
    """IFF_UP of the interface, from sysfs (True where sysfs does not say)."""
    try:
        return bool(int(Path(f"/sys/class/net/{interface}/flags").read_text(), 16) & 0x1)
    except (OSError, ValueError):
        return True


def parse_frames(datas: list[bytes], stamps: bytes, channel_index: int) -> tuple[FrameBatch, str]:
    """Raw ``can_frame`` / ``canfd_frame`` bytes and their SCM_TIMESTAMPING stamps as columns,
    with where the times came from ("hardware", "kernel" or "host")."""
    n = len(datas)
    joined = b"".join(datas)
    if len(joined) == n * CAN_MTU:  # no FD frame in this batch: the common case, no copy
        records = np.frombuffer(joined, _CLASSIC)
        fd = np.zeros(n, bool)
    else:
        fd = np.fromiter(map(len, datas), np.int64, n) == CANFD_MTU
        records = np.frombuffer(b"".join(d if len(d) == CANFD_MTU else d + _PAD for d in datas), _FD)
    can_id = records["can_id"]
    extended = (can_id & CAN_EFF_FLAG) != 0
    remote = (can_id & CAN_RTR_FLAG) != 0
    error = (can_id & CAN_ERR_FLAG) != 0
    length = records["len"]
    frame_flags = records["flags"]
    flags = (FLAG_RX | (extended & ~error) * FLAG_EXTENDED | remote * FLAG_REMOTE | error * FLAG_ERROR
             | fd * FLAG_FD | (fd & ((frame_flags & CANFD_BRS) != 0)) * FLAG_BRS
             | (fd & ((frame_flags & CANFD_ESI) != 0)) * FLAG_ESI).astype(np.uint8)
    len8 = records["len8_dlc"]
    classic_dlc = np.where((length == 8) & (len8 > 8) & (len8 <= 15), len8, np.minimum(length, 15))
    fd_dlc = np.searchsorted(DLC_TO_LENGTH, np.minimum(length, 64))
    dlc = np.where(fd, fd_dlc, classic_dlc).astype(np.uint8)
    data = records["data"].copy()
    data[np.arange(data.shape[1])[None, :] >= length[:, None]] = 0  # padding is not payload
    arbitration_id = np.where(extended | error, can_id & 0x1FFFFFFF, can_id & 0x7FF).astype(np.uint32)
    times, source = _receive_times(stamps, n)
    return FrameBatch(times, np.full(n, channel_index, np.uint8), arbitration_id, flags, dlc, data), source


def _receive_times(raw: bytes, n: int) -> tuple[np.ndarray, str]:
    """The hardware stamp where the driver gives a plausible one, else the kernel's, else now."""
    spec = np.frombuffer(raw, "<i8").reshape(n, 6)
    software = spec[:, 0] * 1_000_000_000 + spec[:, 1]
    hardware = spec[:, 4] * 1_000_000_000 + spec[:, 5]
    use_hardware = (hardware > 0) & (np.abs(hardware - software) < OTHER_CLOCK_NS)
    stamps = np.where(use_hardware, hardware, software)
    source = "hardware" if use_hardware.any() else "kernel"
    missing = stamps <= 0
    if missing.any():
        stamps[missing] = time.time_ns()
        source = "host" if missing.all() else source
    return stamps.astype(np.int64), source
