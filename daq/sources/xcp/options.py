"""The XCP options of ``daq record`` and the ``XcpSource`` they describe.

``add_arguments(parser)`` registers ``--a2l``, ``--xcp can|udp|tcp``, ``--xcp-host``,
``--xcp-port``, ``--measure NAMES[@RASTER]`` (repeatable) and ``--experiment FILE``;
``source_from_args(args, ...)`` returns the source, or None when ``--xcp`` is absent.
A measurement file's ``[xcp]`` table fills in what the command line leaves out.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coldphase.errors import BadInputError
from daq.experiment import TRANSPORTS, load_experiment, parse_measure_option

if TYPE_CHECKING:
    from daq.sources.xcp.source import XcpSource


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("XCP (ECU variables)")
    group.add_argument("--a2l", type=Path, help="the ECU's A2L: addresses, types, conversions, events, transports")
    group.add_argument("--xcp", choices=TRANSPORTS, help="measure ECU variables over XCP on CAN, UDP or TCP")
    group.add_argument("--xcp-host", metavar="HOST", help="XCP on Ethernet: the ECU's address (default: the A2L's)")
    group.add_argument("--xcp-port", type=int, metavar="PORT", help="XCP on Ethernet: the port (default: the A2L's)")
    group.add_argument("--measure", action="append", default=[], metavar="NAMES[@RASTER]",
                       help="variables to measure, comma-separated, at an A2L event (10ms, 100ms, ...; default: "
                            "each variable's default event); repeat for other rasters")
    group.add_argument("--experiment", type=Path, metavar="FILE",
                       help="measurement file (TOML): [[measure]] name = ..., raster = ...; [xcp] transport/host/port")


def source_from_args(args: argparse.Namespace, *, can_interface: str | None = None, can_channel: Any = None,
                     can_options: dict[str, Any] | None = None) -> XcpSource | None:
    """The XCP source the options ask for (XCP on CAN uses the recorder's bus interface and channel)."""
    experiment = load_experiment(args.experiment) if args.experiment is not None else None
    transport = args.xcp or (experiment.xcp.get("transport") if experiment else None)
    if transport is None:
        if args.measure or args.a2l is not None:
            raise BadInputError("--measure and --a2l need --xcp can|udp|tcp")
        return None
    if args.a2l is None:
        raise BadInputError("--xcp needs --a2l (the ECU's A2L file)")
    from daq.sources.xcp.source import XcpSource, XcpSourceConfig  # pyxcp takes seconds to import: only when used
    measures = [m for option in args.measure for m in parse_measure_option(option)]
    if experiment is not None:
        measures += experiment.measures
    if args.xcp_port is not None and not 0 < args.xcp_port < 65536:
        raise BadInputError(f"--xcp-port {args.xcp_port} out of range")
    file_xcp = experiment.xcp if experiment else {}
    return XcpSource(XcpSourceConfig(
        args.a2l, transport, measures,
        host=args.xcp_host or file_xcp.get("host"), port=args.xcp_port or file_xcp.get("port"),
        can_interface=can_interface or "virtual", can_channel=can_channel, can_options=can_options or {},
        time_scale=getattr(args, "time_scale", 1.0),  # daq record --time-scale: a simulator's speed-up
    ))
