"""One CAN bus as a recorder source: a thread that reads frame batches and survives the bus going away.

The receive path is picked by interface: socketcan and udp_multicast read their socket
directly (``rx_socketcan``, ``rx_udp_multicast``), any other python-can backend goes
through ``bus.recv()`` (``rx_python_can``). When the interface fails (link down, USB
adapter pulled, driver error) the failure is logged as an event in the run, the bus is
reopened every ``retry_s`` and recording resumes with a second event saying how long it
was away and every distinct reason a reopen failed meanwhile, in order (which of them a
retry happens to see depends on when it falls, so none is dropped). The bus is opened in the
constructor, so a wrong channel fails before any file is created.
"""

from __future__ import annotations

import select
import sys
import threading
import time
from typing import Callable

from coldphase.errors import DeviceError
from coldphase.records import RecorderEvent
from daq.sources.base import BusCounts, Record, Sink
from daq.sources.can.bus import BusConfig
from daq.sources.can.interface_clock import HOST, INTERFACE_CLOCK
from daq.sources.can.receiver import BusGone, Receiver
from daq.sources.can.rx_python_can import PythonCanReceiver

DRAIN_S = 2.0


def fast_paths() -> dict[str, Callable[[BusConfig, int], Receiver]]:
    """The receivers that read a socket themselves: Linux's recvmsg, poll and ancillary receive times, which
    Windows and macOS lack (there udp_multicast goes through python-can's own recv, as every backend does)."""
    if sys.platform != "linux":
        return {}
    if not hasattr(select, "poll"):  # a Linux Python without it: tests/helpers/windows_like's stand-in
        return {}
    from daq.sources.can.rx_socketcan import SocketcanReceiver
    from daq.sources.can.rx_udp_multicast import UdpMulticastReceiver

    return {"socketcan": SocketcanReceiver, "udp_multicast": UdpMulticastReceiver}


def open_receiver(config: BusConfig, channel_index: int) -> Receiver:
    return fast_paths().get(config.interface, PythonCanReceiver)(config, channel_index)


class CanSource:
    def __init__(self, config: BusConfig, channel_index: int = 0, *, read_s: float = 0.05,
                 retry_s: float = 1.0) -> None:
        self.config = config
        self.channel_index = channel_index
        self.read_s = read_s
        self.retry_s = retry_s
        self.frames = 0
        self.connected = True
        self.sink_error: Exception | None = None
        self._receiver: Receiver | None = open_receiver(config, channel_index)
        self.timestamps = self._receiver.timestamps
        self._dropped_before = 0  # kernel drops of receivers closed by a reconnect
        self._dropped_reported = 0
        self._sink: Sink = lambda record: None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"can-{channel_index}", daemon=True)

    @property
    def dropped(self) -> int:
        """Frames the kernel dropped because this recorder fell behind (zero is the goal)."""
        return self._dropped_before + (self._receiver.dropped if self._receiver else 0)

    def describe(self) -> str:
        return self.config.describe()

    def bus_counts(self) -> BusCounts:
        return BusCounts(self.frames, self.dropped, self.timestamps, self.connected)

    def start(self, sink: Sink) -> None:
        self._sink = sink
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        elif self._receiver is not None and self._thread.ident is None:  # never started: just close the bus
            self._receiver.close()
            self._receiver = None
        if self.sink_error is not None:
            raise self.sink_error

    def _run(self) -> None:
        first = True
        try:
            while not self._stop.is_set():
                receiver = self._receiver if self._receiver is not None else self._reopen()
                if receiver is None:
                    break
                try:
                    batch = receiver.read(self.read_s)
                except BusGone as gone:
                    self._lost(str(gone))
                    continue
                if batch is not None:
                    self.frames += len(batch)
                    self._emit(batch)
                    if first:
                        first = False
                        self.timestamps = receiver.timestamps
                        self._event("can_timestamps", f"{self.config.describe()}: {_stamps_said(self.timestamps)}")
                self._report_drops()
            self._drain_rest()
        finally:
            if self._receiver is not None:
                self._receiver.close()

    def _drain_rest(self) -> None:
        """At stop, what the kernel already holds for us is part of the recording too
        (bounded: a bus that keeps streaming does not hold the recorder open)."""
        deadline = time.monotonic() + DRAIN_S
        while self._receiver is not None and time.monotonic() < deadline:
            try:
                batch = self._receiver.read(0.0)
            except BusGone:
                return
            if batch is None:
                return
            self.frames += len(batch)
            self._emit(batch)

    def _report_drops(self) -> None:
        dropped = self.dropped
        if dropped > self._dropped_reported:
            self._event("can_frames_dropped", f"{self.config.describe()}: the kernel dropped "
                                              f"{dropped - self._dropped_reported} frames ({dropped} in all)")
            self._dropped_reported = dropped

    def _lost(self, reason: str) -> None:
        self._event("can_bus_lost", f"{self.config.describe()}: {reason}; reopening every {self.retry_s:g} s")
        receiver, self._receiver = self._receiver, None
        if receiver is not None:  # it is: a receiver reported its bus gone
            self._dropped_before += receiver.dropped
            receiver.close()
        self.connected = False
        self._lost_at = time.monotonic()

    def _reopen(self) -> Receiver | None:
        """Try once per ``retry_s`` until the bus opens (its receiver) or the source is stopped (None)."""
        meanwhile: dict[str, None] = {}  # distinct reasons, first seen first
        while not self._stop.wait(self.retry_s):
            try:
                self._receiver = open_receiver(self.config, self.channel_index)
            except DeviceError as error:
                meanwhile.setdefault(str(error))
                continue
            self.connected = True
            self._event("can_bus_back", f"{self.config.describe()}: reopened after "
                                        f"{time.monotonic() - self._lost_at:.1f} s"
                                        + (f" (meanwhile: {'; '.join(meanwhile)})" if meanwhile else ""))
            return self._receiver
        return None

    def _event(self, kind: str, detail: str) -> None:
        self._emit(RecorderEvent(time.time_ns(), kind, detail))

    def _emit(self, record: Record) -> None:
        if self.sink_error is not None:
            return
        try:
            self._sink(record)
        except Exception as error:  # noqa: BLE001 - a failing sink (disk full) stops this source; stop() re-raises
            self.sink_error = error
            self._stop.set()


def _stamps_said(kind: str) -> str:
    if kind == INTERFACE_CLOCK:
        return "receive times of the adapter's own clock (counted from its start), mapped onto the recorder's"
    if kind == HOST:
        return "the recorder's read times (the interface gives no receive times)"
    return f"{kind} receive times"
