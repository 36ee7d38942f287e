"""Which CAN bus to record: python-can's own configuration, so every backend it knows works.

Options on the command line win over a python-can configuration file (``--config``,
section ``--context``), which wins over python-can's environment (``CAN_INTERFACE``,
``CAN_CHANNEL``, ``CAN_CONFIG``) and its default files (``~/.canrc``): the same rules as
every python-can tool, so a lab's existing pcan / kvaser / vector / slcan setup records
as it is. Keys python-can does not use itself (``port`` of udp_multicast, ``app_name``
of vector, ...) are passed on to the backend.
"""

from __future__ import annotations

import configparser
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import can

from coldphase.errors import BadInputError, DeviceError, os_reason

# Keys of the resolved configuration that are not options of the backend's constructor.
_NOT_BACKEND = {"interface", "channel"}
_NO_INTERFACE = "no CAN interface: give --interface, or --config with a python-can configuration"


class NoInterfaceError(BadInputError):
    """Nothing names a CAN interface: an error unless the caller has another source (XCP on Ethernet)."""


@dataclass(frozen=True)
class BusConfig:
    interface: str
    channel: Any
    options: dict[str, Any] = field(default_factory=dict)  # bitrate, fd, port, ... as can.Bus takes them

    def describe(self) -> str:
        return f"{self.interface} channel {self.channel}"

    def on_channel(self, channel: Any) -> "BusConfig":
        return replace(self, channel=channel)


def resolve(interface: str | None = None, channel: str | None = None, *, bitrate: int | None = None,
            fd: bool = False, config_file: Path | None = None, context: str | None = None) -> BusConfig:
    """The bus as python-can would open it, from the options given and python-can's configuration."""
    if config_file is not None:
        _check_config_file(config_file, context)
    given: dict[str, Any] = {}
    if interface:
        given["interface"] = interface
    if channel:
        given["channel"] = channel
    if bitrate is not None:
        given["bitrate"] = bitrate
    if fd:
        given["fd"] = True
    try:
        resolved = can.util.load_config(path=config_file, config=given, context=context)
    except can.CanInterfaceNotImplementedError as error:
        if not interface and '"None"' in str(error):  # nothing named one anywhere
            raise NoInterfaceError(_NO_INTERFACE) from None
        raise BadInputError(f"unknown CAN interface: {error}") from None
    except (ValueError, TypeError) as error:  # a malformed CAN_CONFIG or config value
        raise BadInputError(f"bad python-can configuration: {error}") from None
    if not resolved.get("interface"):
        raise NoInterfaceError(_NO_INTERFACE)
    if resolved.get("channel") is None:
        raise BadInputError(f"no channel for interface {resolved['interface']}: give --channel")
    options = {k: v for k, v in resolved.items() if k not in _NOT_BACKEND}
    return BusConfig(str(resolved["interface"]), resolved["channel"], options)


def _check_config_file(path: Path, context: str | None) -> None:
    """python-can reads the file itself, but lets configparser's errors of a malformed one through, and takes
    a --context the file lacks for an empty section (then the environment's bus, or none): both are said here."""
    if not path.is_file():
        raise BadInputError(f"python-can configuration {path}: no such file")
    parser = configparser.ConfigParser()
    try:
        parser.read_string(path.read_text(), source=str(path))
    except OSError as error:
        raise BadInputError(f"cannot read python-can configuration {path}: {os_reason(error)}") from None
    except (UnicodeDecodeError, configparser.Error) as error:
        raise BadInputError(f"malformed python-can configuration {path}: {str(error).splitlines()[0]}") from None
    if context is not None and not parser.has_section(context):
        raise BadInputError(f"python-can configuration {path} has no [{context}] section: "
                            f"it has {', '.join(f'[{s}]' for s in parser.sections()) or 'none'}")


def open_bus(config: BusConfig) -> can.BusABC:
    """python-can's bus; anything it raises while opening becomes one DeviceError line."""
    try:
        return can.Bus(interface=config.interface, channel=config.channel, **config.options)
    except (can.CanError, OSError, ValueError, TypeError, ImportError, NotImplementedError) as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        cause = error.__cause__
        if isinstance(cause, OSError) and cause.strerror and cause.strerror not in reason:
            reason += f" ({cause.strerror})"
        raise DeviceError(f"cannot open {config.describe()}: {reason}") from None
