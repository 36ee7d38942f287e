"""``daq calibrate``: read and write ECU parameters over XCP by their A2L names, as INCA does.

``--set NAME=VALUE`` and ``--file PARAMS`` (TOML or DCM) are checked against the A2L's limits
all together before the first write, so a refused value changes nothing; every write is read
back. ``--save FILE`` writes every CHARACTERISTIC on the ECU as TOML or DCM. pyxcp is imported
in ``run()`` only: ``--help`` stays light.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coldphase.errors import BadInputError

TRANSPORTS = ("udp", "tcp", "can")


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "calibrate", help="read and write ECU parameters (A2L CHARACTERISTICs) over XCP",
        description="Read (UPLOAD) and write (DOWNLOAD, read back) ECU calibration parameters by their A2L names "
                    "in physical units, switch the ECU between its working and reference page, save what is on "
                    "the ECU as a TOML or DCM parameter file and load one.")
    p.add_argument("--a2l", type=Path, required=True, help="the ECU's A2L: CHARACTERISTICs, conversions, limits")
    p.add_argument("--xcp", choices=TRANSPORTS, required=True, help="XCP on UDP, TCP or CAN")
    p.add_argument("--xcp-host", metavar="HOST", help="XCP on Ethernet: the ECU's address (default: the A2L's)")
    p.add_argument("--xcp-port", type=int, metavar="PORT", help="XCP on Ethernet: the port (default: the A2L's)")
    p.add_argument("--interface", default="virtual", help="XCP on CAN: the python-can interface (default: virtual)")
    p.add_argument("--channel", help="XCP on CAN: the python-can channel")
    p.add_argument("--get", action="append", default=[], metavar="NAME",
                   help="print a parameter (comma-separated names, repeatable; 'all' for every one)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="write a parameter in physical units, then read it back (repeatable)")
    p.add_argument("--file", type=Path, metavar="PARAMS", help="write every parameter of a .toml or .dcm file")
    p.add_argument("--page", choices=("working", "reference"),
                   help="make the ECU run on, and XCP access, this page first (the reference page is read-only)")
    p.add_argument("--save", type=Path, metavar="FILE", help="write every CHARACTERISTIC on the ECU to FILE.toml|.dcm")
    p.set_defaults(func=run)


def parse_assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise BadInputError(f"--set {text!r}: write NAME=VALUE")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise BadInputError(f"--set {text!r}: {value!r} is not a number") from None


def run(args: argparse.Namespace) -> int:
    from daq.a2l import load_a2l
    from daq.calibration.client import CalibrationClient, Endpoint
    from daq.calibration.session import apply, planned_writes, save, show

    if args.xcp_port is not None and not 0 < args.xcp_port < 65536:
        raise BadInputError(f"--xcp-port {args.xcp_port} out of range")
    if args.save is not None and args.save.suffix.lower() not in (".toml", ".dcm"):
        raise BadInputError(f"--save {args.save}: a parameter file is .toml or .dcm")
    a2l = load_a2l(args.a2l)
    writes = planned_writes(a2l, args.file, [parse_assignment(s) for s in args.set])  # all checked before any write
    endpoint = Endpoint(args.xcp, args.xcp_host, args.xcp_port, args.interface, args.channel)
    with CalibrationClient(a2l, endpoint) as client:
        if args.page is not None:
            client.set_page(args.page)
        pages = client.pages()
        print(f"ECU on the {pages['ecu']} page, XCP on the {pages['xcp']} page", file=sys.stderr)
        apply(client, writes)
        names = [n.strip() for option in args.get for n in option.split(",") if n.strip()]
        show(client, names)
        if args.save is not None:
            save(client, args.save, f"{endpoint.describe()}, {pages['xcp']} page")
    return 0
