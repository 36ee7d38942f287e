"""ECU variables over XCP (CAN, UDP or TCP), with pyxcp as the master.

``XcpSource(config).start(sink)`` connects, packs the requested variables into one
dynamic DAQ list per event within the limits the slave reports, starts DAQ and
returns; a thread then hands the sink, every ``flush_interval_s``:

- one ``SignalBatch`` per raster: physical values (A2L conversions), timestamps on
  the recorder's clock (ECU time through a fitted offset + drift, ``ClockMap``, with the
  slave's GET_DAQ_CLOCK read once a second where it answers it, ``DaqClockPoller``);
- one ``XcpDaqBatch``: the raw DTOs with receive and ECU times;
- ``RecorderEvent``s: samples lost, connection lost, a gap after a reconnect, and
  at ``stop()`` the statistics (``xcp_stats``).

When DAQ stops arriving and the slave does not answer GET_STATUS (an ECU reset, a
pulled cable), the source closes that session, reconnects every
``reconnect_interval_s`` and re-arms DAQ, marking the gap. Only standard XCP is used
(no simulator back door), so any slave with dynamic DAQ and an A2L will do.

pyxcp quirks handled here: its error handler retries some timeouts forever (the
XCP error matrix's "repeat infinite"), so it is disabled and every failure reaches
the reconnect loop at once; its configuration is traitlets, built in code; its
logging (rich tracebacks on stdout/stderr) is silenced, failures are reported as
events and one-line errors instead.
"""

from __future__ import annotations

import json
import logging
import socket
import threading
import time
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can
import numpy as np
from pyxcp.master import Master
from pyxcp.types import XcpResponseError

from daq.a2l.database import A2lDatabase, load_a2l
from coldphase.errors import BadInputError, DeviceError, UserError
from daq.experiment import TRANSPORTS, MeasureRequest
from coldphase.records import RecorderEvent, SignalBatch, XcpDaqBatch, integer_columns
from daq.sources.base import BusCounts, Sink
from daq.sources.xcp.alloc import allocate
from daq.sources.xcp.clock_map import ClockMap
from daq.sources.xcp.daq_clock import DaqClockPoller
from daq.sources.xcp.plan import PlannedList, check_limits, plan_lists
from daq.sources.xcp.policy import CollectingPolicy
from daq.sources.xcp.samples import sample_columns
from daq.sources.xcp.stats import RasterStats
from daq.xcp import seed_key
from daq.xcp.connection import check_slave, pyxcp_application

log = logging.getLogger("daq.xcp")
_PYXCP_LOG = logging.getLogger("pyxcp.daq")
RECEIVE_BUFFER = 4 << 20  # bytes; the kernel caps it at net.core.rmem_max


@dataclass
class XcpSourceConfig:
    a2l: Path | A2lDatabase
    transport: str  # "can" | "udp" | "tcp"
    measures: list[MeasureRequest]
    host: str | None = None  # default: the A2L's XCP_ON_UDP_IP / XCP_ON_TCP_IP
    port: int | None = None
    can_interface: str = "virtual"  # XCP on CAN: a python-can interface ...
    can_channel: Any = None  # ... and channel, ids from the A2L's XCP_ON_CAN
    can_options: dict[str, Any] = field(default_factory=dict)
    command_timeout_s: float = 1.0
    flush_interval_s: float = 0.1
    stall_timeout_s: float | None = None  # default: 5 cycles of the slowest raster, at least 0.5 s
    reconnect_interval_s: float = 0.5
    time_scale: float = 1.0  # the ECU runs N times real time (a simulator's --speedup): ECU time / wall time
    calibration: list[Any] = field(default_factory=list)  # A2lCharacteristics uploaded once, at the first connect
    seed_key: str | None = None  # --xcp-seed-key: the ECU's seed & key library, or module:function (daq/xcp/seed_key)


class XcpSource:
    def __init__(self, config: XcpSourceConfig) -> None:
        if config.transport not in TRANSPORTS:
            raise BadInputError(f"--xcp must be one of {', '.join(TRANSPORTS)}, not {config.transport!r}")
        self.config = config
        self.a2l = config.a2l if isinstance(config.a2l, A2lDatabase) else load_a2l(config.a2l)
        self.plan: list[PlannedList] = plan_lists(self.a2l, config.measures)
        self._app = self._pyxcp_config()
        self._sink: Sink = lambda item: None
        self._stop = threading.Event()
        self._first_result = threading.Event()
        self._first_error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="xcp-source", daemon=True)
        self._clock = ClockMap(1.0 / config.time_scale)
        self._daq_clock = DaqClockPoller()
        self._stats = [RasterStats(p.event.cycle_ns) for p in self.plan]
        self._dtos_complete = False  # set per flush: the packet counter shows every DTO since the last one came
        self._last_ts = [np.iinfo(np.int64).min] * len(self.plan)
        self._last_sample_ns: int | None = None
        self._lost: tuple[int, str] | None = None  # (gap start, reason) while disconnected
        self._gap: tuple[int, str, int] | None = None  # (start, reason, DAQ restart) until a sample comes
        self.reconnects = 0
        self.unknown_packets = 0
        self.lost_packets = 0  # by the transport counter, over every session
        self.sink_error: Exception | None = None

    # ---- configuration -------------------------------------------------------------
    def _pyxcp_config(self) -> Any:
        cfg = self.config
        app = pyxcp_application(self.a2l, cfg.transport, cfg.host, cfg.port, cfg.command_timeout_s)
        seed_key.configure(app, cfg.seed_key)
        return app

    @property
    def endpoint(self) -> str:
        if self.config.transport == "can":
            return f"CAN {self.config.can_interface}:{self.config.can_channel}"
        eth = self._app.transport.eth
        return f"{self.config.transport.upper()} {eth.host}:{eth.port}"

    # ---- public --------------------------------------------------------------------
    def describe(self) -> str:
        return f"XCP {self.endpoint}"

    def bus_counts(self) -> BusCounts | None:
        """None: XCP is no bus of the recorder's; its samples and losses are its own events."""
        return None

    def start(self, sink: Sink) -> None:
        """Connect and start DAQ; a slave that cannot be reached or cannot hold the lists is a UserError."""
        self._sink = sink
        self._thread.start()
        self._first_result.wait()
        if self._first_error is not None:
            self._thread.join()
            raise self._first_error

    def stop(self) -> None:
        """Stop DAQ, disconnect, deliver what is left and the statistics."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        if self.sink_error is not None:
            raise self.sink_error

    def stats(self) -> dict[str, Any]:
        return {
            "endpoint": self.endpoint, "reconnects": self.reconnects, "unknown_packets": self.unknown_packets,
            "lost_packets": self.lost_packets,
            "clock_rate": self._clock.rate, "clock_mapping_error_ms": round(self._clock.mapping_error_ns / 1e6, 4),
            "clock_max_lag_ms": round(self._clock.max_lag_ns / 1e6, 4),
            "daq_clock": self._daq_clock.summary(),
            "rasters": {p.event.name: s.summary() for p, s in zip(self.plan, self._stats)},
        }

    # ---- connection loop -----------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            policy = CollectingPolicy([p.daq_list() for p in self.plan], _PYXCP_LOG)
            bus = master = None
            armed = False
            try:
                bus = self._can_bus()
                master = Master("can" if bus else "eth", config=self._app, policy=policy,
                                transport_layer_interface=bus)
                _enlarge_receive_buffer(master.transport)
                with master:
                    log.debug("connecting to %s", self.endpoint)
                    self._arm(master, policy)
                    armed = True
                    log.debug("DAQ running")
                    reason = self._pump(master, policy)
                    if reason is None:
                        self._disarm(master, policy)
                    else:
                        self._connection_lost(policy, reason)
                    log.debug("closing the session (%s)", reason or "stop")
            except Exception as error:  # pyxcp raises timeouts, socket and CAN errors alike
                log.debug("session failed: %s", _describe(error))
                if not self._first_result.is_set():
                    self._first_error = error if isinstance(error, UserError) else DeviceError(
                        _refused(error, master, self.endpoint) or f"no XCP slave answers on {self.endpoint}: "
                                                                  f"{_describe(error)}")
                elif self._lost is None and self._gap is None:
                    self._connection_lost(policy, _describe(error))
            finally:
                self._flush(policy)
                self.unknown_packets += policy.unknown_packets
                self.lost_packets += policy.packets.lost
                if bus is not None:
                    with suppress(Exception):
                        bus.shutdown()
            if self._first_error is not None:
                break
            self._first_result.set()
            if not armed:  # the first attempt after a loss is immediate; failed ones are spaced
                self._stop.wait(self.config.reconnect_interval_s)
        self._first_result.set()
        if self._gap is not None:  # stopped before a sample came after the reconnect
            self._emit_gap(self._gap, self._gap[2])
        if self._first_error is None:
            self._emit(RecorderEvent(time.time_ns(), "xcp_stats", json.dumps(self.stats())))

    def _can_bus(self) -> can.BusABC | None:
        if self.config.transport != "can":
            return None
        try:
            return can.Bus(interface=self.config.can_interface, channel=self.config.can_channel,
                           **self.config.can_options)
        except Exception as error:  # python-can raises CanError, OSError, ValueError, ImportError...
            raise DeviceError(f"cannot open {self.endpoint} for XCP: {_describe(error)}") from error

    def _arm(self, master: Master, policy: CollectingPolicy) -> None:
        """CONNECT, check the plan against the slave's limits, allocate and start DAQ."""
        master.connect()
        check_slave(self.a2l, master.slaveProperties, self.endpoint)
        seed_key.unlock(master, self.endpoint, ("daq",))  # UPLOADs of the snapshot are standard commands
        if master.slaveProperties.optionalCommMode:
            master.getCommModeInfo()
        if self.config.calibration and not self._first_result.is_set():
            from daq.calibration.snapshot import snapshot_event

            self._emit(snapshot_event(master, self.config.calibration))
        if not master.slaveProperties.supportsDaq:
            raise DeviceError(f"the XCP slave on {self.endpoint} does not support DAQ")
        info = master.getDaqInfo(include_event_lists=True)
        channels = info.get("channels") or []
        for planned in self.plan:
            if channels and planned.event.channel >= len(channels):
                raise DeviceError(f"the ECU has no event channel {planned.event.channel} ({planned.event.name})")
        check_limits(self.plan, info, int(master.slaveProperties.maxDto),
                     {i: int(c["maxDaqList"]) for i, c in enumerate(channels)})
        allocate(policy)
        policy.arm()
        # The ECU's clock may restart with the session; its pace does not change.
        self._clock = ClockMap(self._clock.rate if self._clock.trusted else 1.0 / self.config.time_scale)
        self._daq_clock.new_session()
        for stats in self._stats:
            stats.new_connection()
        restart_ns = time.time_ns()
        policy.start()
        if self._lost is not None:
            self._gap = (*self._lost, restart_ns)  # marked when the first sample's time is known
            self._lost = None
            self.reconnects += 1
        self._first_result.set()

    def _pump(self, master: Master, policy: CollectingPolicy) -> str | None:
        """Flush until stop() (None) or until the slave is gone (the reason)."""
        while not self._stop.wait(self.config.flush_interval_s):
            self._flush(policy, self._daq_clock.poll(master, policy))
            if policy.session_terminated:
                return "the ECU ended the session (EV_SESSION_TERMINATED)"
            if getattr(master.transport, "status", 1) == 0:
                return "the XCP connection was closed"
            idle = time.monotonic() - policy.last_packet_monotonic
            if idle > self._stall_timeout():
                try:
                    running = master.getStatus().sessionStatus.daqRunning
                except Exception as error:
                    return f"no DAQ for {idle:.1f} s and no answer to GET_STATUS ({_describe(error)})"
                if not running:
                    return "the ECU stopped DAQ"
                policy.last_packet_monotonic = time.monotonic()  # alive, just quiet
        return None

    def _stall_timeout(self) -> float:
        if self.config.stall_timeout_s is not None:
            return self.config.stall_timeout_s
        slowest_ns = max(p.event.cycle_ns for p in self.plan) or 100_000_000
        return max(0.5, 5 * slowest_ns * self._clock.rate / 1e9)

    def _disarm(self, master: Master, policy: CollectingPolicy) -> None:
        with suppress(Exception):
            policy.stop()
        with suppress(Exception):
            master.disconnect()

    def _connection_lost(self, policy: CollectingPolicy, reason: str) -> None:
        # What arrived before the loss belongs before the gap: let pyxcp's listener hand over
        # what it still holds (quiet for 50 ms, at most 0.5 s), then flush.
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline and time.monotonic() - policy.last_packet_monotonic < 0.05:
            time.sleep(0.01)
        self._flush(policy)
        start = self._last_sample_ns or time.time_ns()
        self._lost = (start, reason)
        self._emit(RecorderEvent(start, "xcp_connection_lost", json.dumps({"reason": reason})))

    def _emit_gap(self, gap: tuple[int, str, int], end: int) -> None:
        """The gap runs from the last sample before the loss to the first one after it."""
        start, reason, _ = gap
        self._gap = None
        detail = {"start_ns": start, "end_ns": end, "duration_s": round((end - start) / 1e9, 3), "reason": reason}
        self._emit(RecorderEvent(start, "xcp_gap", json.dumps(detail)))

    # ---- data ----------------------------------------------------------------------
    def _flush(self, policy: CollectingPolicy, clock_read: tuple[int, int] | None = None) -> None:
        """Samples and DTOs since the last flush to the sink; a GET_DAQ_CLOCK read made just before joins
        their (ECU, receive) pairs in one refit, so the fastest of them sets the first segment's line."""
        if not policy.armed:
            return
        rows, raw = policy.drain()
        times = [(np.array([r[1] for r in lr], np.int64), np.array([r[0] for r in lr], np.int64)) for lr in rows]
        pairs = [t for t in times if len(t[0])]
        if clock_read is not None:
            pairs.append((np.array([clock_read[0]], np.int64), np.array([clock_read[1]], np.int64)))
        if pairs:
            self._clock.add(np.concatenate([p[0] for p in pairs]), np.concatenate([p[1] for p in pairs]))
        self._dtos_complete = policy.packets.clean_since_check()
        for index, (planned, list_rows) in enumerate(zip(self.plan, rows)):
            if list_rows:
                self._emit_signals(index, planned, policy, list_rows, *times[index])
        if len(raw):
            self._emit(raw)

    def _emit_signals(self, index: int, planned: PlannedList, policy: CollectingPolicy,
                      rows: list, ecu_ns: np.ndarray, host_ns: np.ndarray) -> None:
        column_of = {name: i for i, (name, _) in enumerate(policy.daq_lists[index].headers)}
        order = [column_of[m.name] for m in planned.measurements]  # pyxcp delivers in ODT order
        names = [m.name for m in planned.measurements]
        values, exact = integer_columns(names, sample_columns(planned.measurements, [r[2] for r in rows], order))
        stamps = self._clock.map(ecu_ns)
        ramp = np.arange(len(stamps), dtype=np.int64)  # keep each raster strictly increasing across refits
        stamps = np.maximum.accumulate(np.maximum(stamps, self._last_ts[index] + 1) - ramp) + ramp
        if self._gap is not None:
            self._emit_gap(self._gap, min(self._gap[2], int(stamps[0])))
        self._last_ts[index] = int(stamps[-1])
        self._last_sample_ns = max(self._last_sample_ns or 0, int(stamps[-1]))
        stats = self._stats[index]
        gaps = stats.add(ecu_ns, host_ns, host_ns - stamps)
        if self._dtos_complete:  # every DTO came (packet counter): cycles the ECU skipped or ran late on
            stats.never_sent(gaps)
        for position, missing in gaps:
            detail = {"raster": planned.event.name, "lost": missing, "not_sent": self._dtos_complete}
            self._emit(RecorderEvent(int(stamps[max(position, 0)]), "xcp_samples_lost", json.dumps(detail)))
        self._emit(SignalBatch(planned.event.name, names, stamps, values, [m.unit for m in planned.measurements],
                               exact))

    def _emit(self, item: SignalBatch | XcpDaqBatch | RecorderEvent) -> None:
        """Hand ``item`` to the sink; a failing sink (disk full...) stops the source, stop() re-raises."""
        if self.sink_error is not None:
            return
        try:
            self._sink(item)
        except Exception as error:
            self.sink_error = error
            self._stop.set()


def _enlarge_receive_buffer(transport: Any) -> None:
    """A few MB of socket buffer for XCP on Ethernet: pyxcp's listener runs in Python and a
    busy host stalls it for tens of ms, while the default ~200 kB (about 200 small
    datagrams, each charged ~1 kB) overflows within 20 ms at 10,000 DTOs/s."""
    sock = getattr(transport, "sock", None)
    if sock is not None:
        with suppress(OSError):
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)


ERROR_MEANINGS = {  # ASAM MCD-1 XCP 1.4, part 2, the error codes a DAQ setup meets
    "ERR_DAQ_CONFIG": "the DAQ list is not valid for this slave: a variable it cannot sample at that event?",
    "ERR_OUT_OF_RANGE": "a parameter is out of the slave's range",
    "ERR_MEMORY_OVERFLOW": "the slave's DAQ memory is full",
    "ERR_ACCESS_DENIED": "the slave denies access to a variable's memory",
    "ERR_ACCESS_LOCKED": "the resource is locked: seed and key needed (--xcp-seed-key)",
    "ERR_MODE_NOT_VALID": "the DAQ list mode is not supported",
    "ERR_CMD_UNKNOWN": "the slave does not implement the command",
    "ERR_SEQUENCE": "the command came out of the slave's expected order",
}


def _refused(error: BaseException, master: Master | None, endpoint: str) -> str | None:
    """The slave answered a command with an error packet: say which command it refused and why,
    not that no slave answers (None for anything else)."""
    if not isinstance(error, XcpResponseError):
        return None
    code = str(error.get_error_code()).split(".")[-1]
    command = getattr(getattr(master, "transport", None), "last_command_sent", None)
    name = getattr(command, "name", None) or "a command"
    meaning = ERROR_MEANINGS.get(code)
    return (f"the XCP slave on {endpoint} answered and refused {name} with {code}"
            + (f" ({meaning})" if meaning else ""))


def _describe(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__
