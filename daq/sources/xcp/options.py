"""The XCP options of ``daq record`` and the ``XcpSource`` they describe.

``add_arguments(parser)`` registers ``--a2l``, ``--xcp can|udp|tcp``, ``--xcp-host``,
``--xcp-port``, ``--xcp-seed-key``, ``--measure NAMES[@RASTER]`` (repeatable) and ``--experiment FILE``;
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
    add_seed_key_argument(group)
    group.add_argument("--measure", action="append", default=[], metavar="NAMES[@RASTER]",
                       help="variables to measure, comma-separated, at an A2L event (10ms, 100ms, ...; default: "
                            "each variable's default event); repeat for other rasters")
    group.add_argument("--calibration-snapshot", action="append", default=[], metavar="NAMES",
                       help="CHARACTERISTICs to UPLOAD at the start and store in the run file (comma-separated, "
                            "repeatable; 'all' for every one); the test sheet's [calibration] snapshot adds to them")
    group.add_argument("--experiment", type=Path, metavar="FILE",
                       help="measurement file (TOML): [[measure]] name = ..., raster = ...; [xcp] transport/host/port")


def add_seed_key_argument(group: Any) -> None:
    """``--xcp-seed-key``, of daq record and daq calibrate alike."""
    group.add_argument("--xcp-seed-key", metavar="LIB|MODULE:FUNCTION",
                       help="a production ECU's locked resources (DAQ, CAL/PAG): its supplier's seed & key library "
                            "(.dll, .so: XCP_ComputeKeyFromSeed, as INCA and CANape load it) or a Python function "
                            "(resource, seed) -> key")


def snapshot_request(args: argparse.Namespace, test_sheet: dict[str, Any] | None) -> list[str]:
    """The CHARACTERISTICs to snapshot: ``--calibration-snapshot`` and the sheet's ``[calibration] snapshot``."""
    names = [n.strip() for option in args.calibration_snapshot for n in option.split(",") if n.strip()]
    listed = ((test_sheet or {}).get("calibration") or {}).get("snapshot") or []
    if isinstance(listed, str) or not all(isinstance(n, str) for n in listed):
        raise BadInputError("the test sheet's [calibration] snapshot must be a list of names")
    names += [n for n in listed if n not in names]
    return ["all"] if "all" in names else names


def source_from_args(args: argparse.Namespace, *, can_interface: str | None = None, can_channel: Any = None,
                     can_options: dict[str, Any] | None = None,
                     test_sheet: dict[str, Any] | None = None) -> XcpSource | None:
    """The XCP source the options ask for (XCP on CAN uses the recorder's bus interface and channel)."""
    experiment = load_experiment(args.experiment) if args.experiment is not None else None
    transport = args.xcp or (experiment.xcp.get("transport") if experiment else None)
    snapshot = snapshot_request(args, test_sheet)
    if transport is None:
        if args.measure or args.a2l is not None or args.calibration_snapshot:
            raise BadInputError("--measure, --calibration-snapshot and --a2l need --xcp can|udp|tcp")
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
    from daq.a2l.database import load_a2l
    from daq.calibration.snapshot import snapshot_characteristics

    # Without a calibration snapshot (CHARACTERISTICs through pya2l's API) a first start of a large
    # A2L may read only the measured names' blocks (daq/a2l/scan.py).
    a2l = load_a2l(args.a2l, None if snapshot else [m.name for m in measures])
    return XcpSource(XcpSourceConfig(
        a2l, transport, measures,
        host=args.xcp_host or file_xcp.get("host"), port=args.xcp_port or file_xcp.get("port"),
        can_interface=can_interface or "virtual", can_channel=can_channel, can_options=can_options or {},
        time_scale=getattr(args, "time_scale", 1.0),  # daq record --time-scale: a simulator's speed-up
        calibration=snapshot_characteristics(a2l, snapshot) if snapshot else [],
        seed_key=args.xcp_seed_key or file_xcp.get("seed_key"),
    ))
