"""Drives the simulated ECU's XCP slave like the simulator will: write memory, trigger events.

Every tick k writes values that are exact in float32 and carry k (``ExhValveOpen = k``),
so a test can tell which tick a sample came from and check every value exactly.
Run as a script it is the ECU in a separate process:
``python -m tests.helpers.xcp_ecu_driver udp|tcp|can SPEEDUP SECONDS [RESET_AT_TICK|-] [CAN_CHANNEL]``.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from dataclasses import replace

import can
import numpy as np

from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sim.ecu.xcp_slave.protocol import SessionLimits

TICK_NS = 10_000_000


def values(k: int) -> dict[str, float]:
    return {
        "IgnAngleAct": 10 + (k % 200) * 0.125,
        "IgnAngleMbt": 30 - (k % 50) * 0.25,
        "ExhValveOpen": float(k),
        "LambdaAct": 1.0 + (k % 16) / 64,
        "InjFuelMassFlow": (k % 1000) / 1024,
        "CatHeatActive": (k // 10) % 2,
    }


class EcuDriver:
    """A thread ticking the ECU at ``speedup`` x real time; records each tick's wall time."""

    def __init__(self, slave: XcpSlave, memory: EcuMemory, speedup: float = 1.0, reset_at: int | None = None,
                 silent: frozenset[int] = frozenset(), reset_kind: str = "reset") -> None:
        self.slave, self.memory, self.speedup, self.reset_at = slave, memory, speedup, reset_at
        self.reset_kind = reset_kind  # "reset" (the ECU says EV_SESSION_TERMINATED) or "power_cut" (silent)
        self.silent = silent  # ticks whose events the ECU skips: samples lost as far as the master can tell
        self.tick_wall_ns: list[int] = []  # when each tick happened
        self.start_wall_ns = 0  # tick k was due at start_wall_ns + k * period_ns
        self.period_ns = int(TICK_NS / speedup)
        self.reset_tick: int | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> "EcuDriver":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    @property
    def ticks(self) -> int:
        return len(self.tick_wall_ns)

    def due_ns(self, ticks) -> "np.ndarray":
        """When ``ticks`` were due: the ideal ECU clock on the wall clock (a late tick is the driver's fault)."""
        return self.start_wall_ns + np.asarray(ticks, np.int64) * self.period_ns

    def _run(self) -> None:
        period = 0.01 / self.speedup
        start, self.start_wall_ns = _clocks_together()
        k = 0
        while not self._stop.is_set():
            if self.reset_at is not None and k == self.reset_at:
                getattr(self.slave, self.reset_kind)()
                self.reset_tick = k  # ECU time restarts, as the simulator's does after key-on
            self.memory.write_values(values(k))
            self.tick_wall_ns.append(time.time_ns())
            ecu_ns = (k - (self.reset_tick or 0)) * TICK_NS
            if k not in self.silent:
                self.slave.trigger_event(0, ecu_ns)
                if k % 10 == 0:
                    self.slave.trigger_event(1, ecu_ns)
            k += 1
            delay = start + k * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)


def _clocks_together(within_ns: int = 50_000) -> tuple[float, int]:
    """The monotonic clock the ticks are scheduled on and the wall clock their due times are given in, read at
    one instant: a thread switched out between two plain reads (the GIL, a loaded machine) once put every due
    time 1.1 ms after its tick, and a sample mapped exactly could then look early."""
    while True:
        before = time.time_ns()
        mono = time.monotonic()
        after = time.time_ns()
        if after - before <= within_ns:
            return mono, (before + after) // 2


def main(argv: list[str]) -> int:
    """Serve, print the port, tick from "go" on stdin for SECONDS, print the ticks' wall times as JSON.

    argv: TRANSPORT SPEEDUP SECONDS [RESET_AT|-] [CAN_GROUP|-] [allocated: MAX_DAQ counts allocated lists]"""
    transport, speedup, seconds = argv[0], float(argv[1]), float(argv[2])
    reset_at = int(argv[3]) if len(argv) > 3 and argv[3] != "-" else None
    limits = SessionLimits.for_ethernet()
    if len(argv) > 5 and argv[5] == "allocated":
        limits = replace(limits, max_daq_counts_allocated=True)
    memory = EcuMemory()
    slave = XcpSlave(memory, generate_a2l())
    bus = None
    port = 0
    if transport == "can":
        bus = can.Bus(interface="udp_multicast", channel=argv[4])
        slave.serve_can(bus)
    else:
        serve = slave.serve_udp if transport == "udp" else slave.serve_tcp
        port = serve("127.0.0.1", 0, limits=limits)
    print(port, flush=True)
    sys.stdin.readline()
    deadline = time.monotonic() + 120  # "go" may come before the master (another process) has armed DAQ
    while not slave.daq_running and time.monotonic() < deadline:
        time.sleep(0.01)
    driver = EcuDriver(slave, memory, speedup, reset_at).start()
    time.sleep(seconds)
    driver.stop()
    print(json.dumps({"tick_wall_ns": driver.tick_wall_ns, "start_wall_ns": driver.start_wall_ns,
                      "period_ns": driver.period_ns}), flush=True)
    slave.close()
    if bus is not None:
        bus.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
