"""Start the simulated ECU's XCP slave for ``daq simulate --xcp ...``.

``spec`` names the transports (a list, as repeated ``--xcp`` options give it, or a
comma-separated string), each optionally with its port: ``"udp"``, ``"tcp:5556"``,
``["udp", "can"]``. The A2L served by GET_ID is generated from the same memory table
the slave reads (``daq.sim.ecu.a2l_gen``).
"""

from __future__ import annotations

import can

from coldphase.errors import BadInputError, DeviceError, os_reason
from daq.sim.ecu.a2l_gen import CAN_ID_MASTER, CAN_ID_SLAVE, ETH_ADDRESS, ETH_PORT, generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages


def parse_spec(spec: str | list[str], default_port: int = ETH_PORT) -> list[tuple[str, int | None]]:
    """``"udp,tcp:5556"`` -> [("udp", 5555), ("tcp", 5556)]; CAN has no port."""
    items = spec.split(",") if isinstance(spec, str) else [p for s in spec for p in s.split(",")]
    result = []
    for item in (s.strip() for s in items if s.strip()):
        name, _, port_text = item.partition(":")
        if name not in ("udp", "tcp", "can"):
            raise BadInputError(f"--xcp {spec!r}: {name!r} is not one of udp, tcp, can")
        port: int | None = None
        if name != "can":
            try:
                port = int(port_text) if port_text else default_port
            except ValueError:
                raise BadInputError(f"--xcp {spec!r}: {port_text!r} is not a port number") from None
            if not 0 <= port < 65536:
                raise BadInputError(f"--xcp {spec!r}: port {port} out of range")
        result.append((name, port))
    if not result:
        raise BadInputError("--xcp needs at least one of udp, tcp, can")
    return result


def simulated_slave(memory: EcuMemory, calibration: CalibrationPages | None = None, locked: int = 0) -> XcpSlave:
    """The simulated ECU's slave over ``memory`` (and ``calibration``), ``locked`` resources behind seed & key."""
    return XcpSlave(memory, generate_a2l(), calibration, locked)


def start_slaves(slave: XcpSlave, spec: str | list[str], *, host: str = ETH_ADDRESS, port: int = ETH_PORT,
                 bus: can.BusABC | None = None) -> list[XcpSlave]:
    """``slave`` served on every transport of ``spec``; call trigger_event on each."""
    try:
        for name, item_port in parse_spec(spec, port):
            if name == "udp" and item_port is not None:
                slave.serve_udp(host, item_port)
            elif name == "tcp" and item_port is not None:
                slave.serve_tcp(host, item_port)
            elif bus is None:
                raise BadInputError("--xcp can needs the simulator's CAN bus")
            else:
                slave.serve_can(bus, CAN_ID_MASTER, CAN_ID_SLAVE)
    except OSError as error:
        slave.close()
        raise DeviceError(f"cannot serve XCP on {host}: {os_reason(error)}") from error
    except BadInputError:
        slave.close()
        raise
    return [slave]
