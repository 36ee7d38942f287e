"""The simulated ECU as an XCP slave: its memory image and calibration pages served over UDP, TCP and CAN.

The simulator writes ``EcuMemory`` every 10 ms tick and then calls
``trigger_event(channel, ecu_time_ns)`` (event 0 "10ms" every tick, event 1 "100ms"
every tenth); every transport's session then sends the DTOs of its running DAQ lists.
pyxcp ships no slave (its tests feed canned bytes), so this one is written to the
standard, byte by byte, and checked against pyxcp as the master.
"""

from __future__ import annotations

from dataclasses import replace

import can

from daq.sim.ecu.a2l_gen import CAN_ID_MASTER, CAN_ID_SLAVE, ETH_ADDRESS, ETH_PORT
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages
from daq.sim.ecu.xcp_slave.clock import EcuClock
from daq.sim.ecu.xcp_slave.protocol import ProtocolSession, SessionLimits
from daq.sim.ecu.xcp_slave.transports import CanTransport, SlaveTransport, TcpTransport, UdpTransport

__all__ = ["XcpSlave"]


class XcpSlave:
    """One ECU, any number of transports; each transport holds its own master session."""

    def __init__(self, memory: EcuMemory, a2l_text: str, calibration: CalibrationPages | None = None,
                 locked: int = 0) -> None:
        self.memory = memory
        self.locked = locked  # resources each CONNECT locks behind seed & key (seed_key.py)
        self.calibration = calibration if calibration is not None else CalibrationPages()  # one ECU: shared
        self.a2l_text = a2l_text
        self.clock = EcuClock()
        self._transports: list[SlaveTransport] = []

    def _session(self, limits: SessionLimits) -> ProtocolSession:
        return ProtocolSession(self.memory, self.a2l_text, self.clock, replace(limits, locked=self.locked),
                               calibration=self.calibration)

    # ``limits`` (optional) stands in for a smaller ECU: tests and benchmarks use it to
    # check that the master packs within what the slave reports.

    def _add(self, transport: SlaveTransport) -> None:
        self._transports.append(transport)
        transport.start()

    def serve_udp(self, host: str = ETH_ADDRESS, port: int = ETH_PORT, limits: SessionLimits | None = None) -> int:
        """Serve XCP on UDP; returns the bound port (pass 0 for any free one)."""
        transport = UdpTransport(self._session(limits or SessionLimits.for_ethernet()), host, port)
        self._add(transport)
        return transport.port

    def serve_tcp(self, host: str = ETH_ADDRESS, port: int = ETH_PORT, limits: SessionLimits | None = None) -> int:
        """Serve XCP on TCP; returns the bound port (pass 0 for any free one)."""
        transport = TcpTransport(self._session(limits or SessionLimits.for_ethernet()), host, port)
        self._add(transport)
        return transport.port

    def serve_can(self, bus: can.BusABC, rx_id: int = CAN_ID_MASTER, tx_id: int = CAN_ID_SLAVE) -> None:
        """Serve XCP on CAN on ``bus`` (ids as the A2L's XCP_ON_CAN gives them)."""
        self._add(CanTransport(self._session(SessionLimits.for_can()), bus, rx_id, tx_id))

    @property
    def daq_running(self) -> bool:
        """Whether any master has started DAQ (a driver waits for it instead of guessing a delay)."""
        return any(transport.session.daq.running for transport in self._transports)

    def trigger_event(self, event_channel: int, ecu_time_ns: int) -> None:
        """One occurrence of an event: sample the memory image into DTOs on every session."""
        ticks = self.clock.tick(ecu_time_ns)
        for transport in self._transports:
            packets = transport.session.sample(event_channel, ticks)
            if packets:
                transport.send_packets(packets)

    def reset(self) -> None:
        """Simulate an ECU reset: connections and DAQ configuration dropped, clock from zero.

        Connected masters get EV_SESSION_TERMINATED first, as from an ECU that resets itself."""
        self.clock.reboot()
        for transport in self._transports:
            transport.send_packets(transport.session.reset())
            transport.drop_master()

    def power_cut(self) -> None:
        """Like reset(), but the masters are told nothing: they find out by timeout."""
        self.clock.reboot()
        for transport in self._transports:
            transport.session.reset()
            transport.drop_master()

    def close(self) -> None:
        for transport in self._transports:
            transport.close()
        self._transports = []
