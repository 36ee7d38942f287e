"""pyxcp's application (its configuration) for one A2L and transport: what the recorder's XCP source and
``daq calibrate`` both connect with, below both so neither imports the other.

pyxcp's configuration is traitlets, built here in code from the A2L's IF_DATA XCP; its error
handler retries some timeouts forever (the XCP error matrix's "repeat infinite"), so it is
disabled and every failure reaches the caller at once; its logging (rich tracebacks on
stdout/stderr) is silenced, failures are reported by the callers in one line instead.
"""

from __future__ import annotations

import logging
import socket
from typing import Any

from pyxcp.config import create_application_from_config

from coldphase.errors import BadInputError, DeviceError, os_reason
from daq.a2l.database import CAN_FD_FLAG, A2lDatabase
from daq.a2l.symbols import module_byte_order

# MOD_COMMON's BYTE_ORDER -> the byte order a slave names in its CONNECT response (pyxcp's names).
_CONNECT_ORDER = {"MSB_LAST": "INTEL", "MSB_FIRST": "MOTOROLA"}


def _silence_pyxcp() -> None:
    """pyxcp logs under "pyxcp" (with a rich handler), and its event handlers under their bare
    class names ("SessionStateEventHandler"), which reach the root logger and stderr."""
    from pyxcp.events import EventHandler

    names = ["pyxcp", EventHandler.__name__] + [cls.__name__ for cls in EventHandler.__subclasses__()]
    for name in names:
        logger = logging.getLogger(name)
        for handler in list(logger.handlers):
            logger.removeHandler(handler)
        logger.addHandler(logging.NullHandler())
        logger.propagate = False
        logger.setLevel(logging.CRITICAL + 1)


def pyxcp_application(a2l: A2lDatabase, transport_name: str, host: str | None, port: int | None,
                      timeout_s: float) -> Any:
    """pyxcp's configuration for ``transport_name`` ("can", "udp", "tcp"), ids and address from the
    A2L's IF_DATA XCP unless ``host``/``port`` say otherwise; its own retries and logging off."""
    general = {"disable_error_handling": True, "max_retries": 0, "connect_retries": 0}
    if transport_name == "can":
        transport = {"CAN": _can_config(a2l)}
    else:
        default = a2l.transports.first_eth(transport_name)
        host = host or (default.host if default else None)
        port = port or (default.port if default else None)
        if host is None or port is None:
            block = f"XCP_ON_{transport_name.upper()}_IP"
            has = f"{block} without an address" if default else f"no {block}"
            raise BadInputError(f"{a2l.path.name} has {has}: give --xcp-host and --xcp-port")
        _resolvable(host, int(port))
        transport = {"Eth": {"host": host, "port": int(port), "protocol": transport_name.upper(),
                             "ipv6": ":" in host}}  # an IPV6 address (a HOST_NAME has no colon)
    app = create_application_from_config({"Transport": transport, "General": general}, log_level=logging.CRITICAL)
    _silence_pyxcp()
    app.transport.layer = "CAN" if transport_name == "can" else "ETH"
    app.transport.timeout = timeout_s
    return app


def _resolvable(host: str, port: int) -> None:
    """pyxcp's Eth transport fails to resolve a host name half-built, and its destructor then prints a
    traceback of its own at exit: a name no resolver knows is said here, before pyxcp is given it."""
    try:
        socket.getaddrinfo(host, port)
    except socket.gaierror as error:
        raise DeviceError(f"cannot resolve the XCP host {host!r}: {os_reason(error)}") from None
    except UnicodeError:  # a name IDNA cannot encode (a label over 63 characters)
        raise BadInputError(f"--xcp-host {host!r} is not a host name") from None


def _can_config(a2l: A2lDatabase) -> dict[str, Any]:
    """pyxcp's CAN settings from the A2L's first XCP_ON_CAN: its ids (bit 31 extended, as pyxcp reads
    them; the A2L's CAN FD flag, bit 30, becomes pyxcp's ``fd``), broadcast id and MAX_DLC_REQUIRED."""
    if not a2l.transports.can:
        raise BadInputError(f"{a2l.path.name} has no XCP_ON_CAN: XCP on CAN needs its CAN_ID_MASTER and CAN_ID_SLAVE")
    can_block = a2l.transports.can[0]
    if can_block.master is None or can_block.slave is None:
        raise BadInputError(f"{a2l.path.name}: its XCP_ON_CAN has no CAN_ID_MASTER and CAN_ID_SLAVE")
    config = {"can_id_master": can_block.master & ~CAN_FD_FLAG, "can_id_slave": can_block.slave & ~CAN_FD_FLAG,
              "fd": can_block.fd, "max_dlc_required": can_block.max_dlc_required}
    if can_block.broadcast is not None:
        config["can_id_broadcast"] = can_block.broadcast & ~CAN_FD_FLAG
    return config


def check_slave(a2l: A2lDatabase, slave: Any, where: str) -> None:
    """What the slave's CONNECT answer (pyxcp's ``slaveProperties``) says, against what the recorder and
    ``daq calibrate`` take for granted: the A2L's byte order, and memory addressed in bytes."""
    check_byte_order(a2l, str(slave.byteOrder), where)
    check_address_granularity(str(slave.addressGranularity), where)


def check_address_granularity(granularity: str, where: str) -> None:
    """A slave whose addresses count words or dwords (ADDRESS_GRANULARITY, a DSP with 16-bit memory cells): pyxcp
    sizes its DAQ entries and uploads in bytes where the standard counts such cells, so every value would be read
    from the wrong place or length; refused rather than read wrong."""
    if granularity != "BYTE":
        raise DeviceError(f"the XCP slave on {where} addresses its memory in {granularity}s (CONNECT's "
                          "ADDRESS_GRANULARITY): only byte-addressed slaves are supported (pyxcp counts DAQ entries "
                          "and uploads in bytes)")


def check_byte_order(a2l: A2lDatabase, slave_order: str, where: str) -> None:
    """The A2L's byte order (MOD_COMMON, MSB_LAST where it gives none) against the one the slave's CONNECT
    answer gives: pyxcp decodes every DAQ value in the slave's, the A2L describes the ECU's memory (and
    ``daq calibrate`` writes in its order), so where they differ every multi-byte value would be read and
    written byte-swapped without a word; most often the A2L is another ECU's (or another build's). The
    words-swapped orders (MSB_FIRST_MSW_LAST, MSB_LAST_MSW_FIRST) are neither, so refused alike."""
    declared = module_byte_order(a2l.db) or "MSB_LAST"
    slave = str(slave_order)
    if _CONNECT_ORDER.get(declared) == slave:
        return
    answered = next((k for k, v in _CONNECT_ORDER.items() if v == slave), slave)
    stores = f"{declared} ({_CONNECT_ORDER[declared].title()}, MOD_COMMON BYTE_ORDER)" if declared in \
        _CONNECT_ORDER else f"{declared} (MOD_COMMON BYTE_ORDER: its 32-bit values' words swapped)"
    raise BadInputError(f"{a2l.path.name} says the ECU stores its data {stores}, the XCP slave on {where} answered "
                        f"CONNECT with {answered} ({slave.title()}): every value would be read byte-swapped; is the "
                        "A2L this ECU's?")
