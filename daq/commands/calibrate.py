"""``daq calibrate``: read and write ECU parameters over XCP by their A2L names, as INCA does, or offline
in an ECU image (``--image``: Intel HEX, S-record, binary) through the same memory interface.

``--set NAME=VALUE`` and ``--file PARAMS`` (TOML or DCM) are checked against the A2L's limits
all together before the first write, so a refused value changes nothing; every write is read
back. ``--save FILE`` writes every CHARACTERISTIC on the ECU as TOML or DCM. ``--diff A B`` compares two
datasets (exit 1 when they differ), ``--download IMAGE`` and ``--upload-image OUT`` move a whole dataset,
and the A2L's EPK is checked against every image and ECU involved. pyxcp is imported in ``run()`` only:
``--help`` stays light.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coldphase.errors import EXIT_USAGE, BadInputError, UserError
from coldphase.output_options import add_force_quiet, refuse_existing
from daq.sources.xcp.options import add_seed_key_argument

if TYPE_CHECKING:  # pya2ldb is imported only when a command reads an A2L
    from daq.a2l.database import A2lDatabase

TRANSPORTS = ("udp", "tcp", "can")


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "calibrate", help="read and write ECU parameters (A2L CHARACTERISTICs) over XCP",
        description="Read (UPLOAD) and write (DOWNLOAD, read back) ECU calibration parameters by their A2L names "
                    "in physical units, switch the ECU between its working and reference page, save what is on "
                    "the ECU as a TOML or DCM parameter file and load one.")
    p.add_argument("--a2l", type=Path, required=True, help="the ECU's A2L: CHARACTERISTICs, conversions, limits")
    p.add_argument("--xcp", choices=TRANSPORTS, help="XCP on UDP, TCP or CAN (not with --image: offline)")
    p.add_argument("--xcp-host", metavar="HOST", help="XCP on Ethernet: the ECU's address (default: the A2L's)")
    p.add_argument("--xcp-port", type=int, metavar="PORT", help="XCP on Ethernet: the port (default: the A2L's)")
    add_seed_key_argument(p)
    p.add_argument("--interface", default="virtual", help="XCP on CAN: the python-can interface (default: virtual)")
    p.add_argument("--channel", help="XCP on CAN: the python-can channel")
    p.add_argument("--get", action="append", default=[], metavar="NAME",
                   help="print a parameter (comma-separated names, repeatable; 'all' for every one)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="write a parameter in physical units, then read it back (repeatable)")
    p.add_argument("--file", type=Path, metavar="PARAMS", help="write every parameter of a .toml, .dcm or .cdfx file")
    p.add_argument("--page", choices=("working", "reference"),
                   help="make the ECU run on, and XCP access, this page first (the reference page is read-only)")
    p.add_argument("--save", type=Path, metavar="FILE",
                   help="write every CHARACTERISTIC on the ECU to FILE.toml|.dcm|.cdfx")
    _add_image_options(p)
    add_force_quiet(p, "--save FILE, --out IMAGE, --upload-image OUT (and go on past an EPK mismatch)")
    p.set_defaults(func=run)


def _add_image_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--image", type=Path, metavar="IMAGE",
                   help="offline: the parameters of an ECU image (.hex, .s19/.s28/.s37/.srec/.mot, .bin), no ECU")
    p.add_argument("--out", type=Path, metavar="IMAGE", help="with --image: the new image --set/--file write")
    p.add_argument("--image-base", type=lambda text: int(text, 0), metavar="ADDRESS",
                   help="the address of a binary (.bin) image's first byte")
    p.add_argument("--diff", nargs=2, metavar=("A", "B"),
                   help="compare two datasets, each an image, a .toml/.dcm/.cdfx file or 'ecu'; exit 1 when they "
                        "differ")
    p.add_argument("--download", type=Path, metavar="IMAGE",
                   help="write an image to the ECU's working page, then BUILD_CHECKSUM over each segment")
    p.add_argument("--upload-image", type=Path, metavar="OUT", help="read the ECU's working page into an image")


def parse_assignment(text: str) -> tuple[str, float | int]:
    """NAME=VALUE; a whole number stays an integer (a uint64 is written exactly). Without ``=`` it is a
    usage error (exit 2, as argparse's); a value that is not a number is bad input (exit 3)."""
    name, sep, value = text.rpartition("=")
    if not sep or not name.strip():
        raise UserError(f"--set {text!r}: write NAME=VALUE", EXIT_USAGE)
    try:
        return name.strip(), int(value.strip())
    except ValueError:
        pass
    try:
        return name.strip(), float(value)
    except ValueError:
        raise BadInputError(f"--set {text!r}: {value!r} is not a number") from None


def _refuse_reference_writes(a2l: A2lDatabase, page: str | None, writes: list) -> None:
    """The A2L declares the reference page read-only: writing there is refused before connecting."""
    from daq.calibration.pages import pages_for

    if page == "reference" and writes:
        held = {w.c.segment.number for w in writes if w.c.segment is not None}
        segment, number = next(((s, n) for s, n in pages_for(a2l, "reference") if s.number in held),
                               pages_for(a2l, "reference")[0])
        raise BadInputError(f"--page reference: page {number} of segment {segment.name} is the reference page, "
                            f"read-only in {a2l.path.name} (XCP_WRITE_ACCESS_NOT_ALLOWED): nothing written; "
                            f"use --page working")


def _check_options(args: argparse.Namespace) -> None:
    """Which datasets the options name, before any file is read: a wrong combination is a usage error."""
    online = args.download or args.upload_image or (args.diff and "ecu" in args.diff) or not (args.image or args.diff)
    if args.image is not None and (args.xcp or args.download or args.upload_image):
        raise UserError("--image is offline (no ECU): put an image on the ECU with --xcp ... --download IMAGE",
                        EXIT_USAGE)
    if online and args.xcp is None:
        raise UserError("give --xcp udp|tcp|can to reach the ECU, or --image IMAGE to work offline", EXIT_USAGE)
    if args.image is not None and (args.set or args.file) and args.out is None:
        raise UserError("--image with --set/--file writes a new image: give --out IMAGE", EXIT_USAGE)
    if args.out is not None and args.image is not None and args.out.resolve() == args.image.resolve():
        raise BadInputError(f"--out {args.out}: an image is never written in place: give another file")
    if args.out is not None and args.image is None:
        raise UserError("--out IMAGE is the image --image ... --set writes; from the ECU use --upload-image",
                        EXIT_USAGE)
    if args.diff and (args.set or args.file or args.save or args.get or args.image):
        raise UserError("--diff A B compares only: give --get/--set/--save without it", EXIT_USAGE)
    if args.page is not None and args.xcp is None:  # an image has one page: the option was once ignored unsaid
        raise UserError("--page switches the ECU's page: give --xcp udp|tcp|can", EXIT_USAGE)
    if any(not names.replace(",", "").strip() for names in args.get):
        raise UserError("--get needs a parameter name (or 'all')", EXIT_USAGE)
    names = [text.partition("=")[0].strip() for text in args.set]
    twice = next((name for name in names if names.count(name) > 1), None)
    if twice is not None:  # the last would win unsaid
        raise UserError(f"--set {twice} is given twice: give each parameter once", EXIT_USAGE)
    if args.xcp_port is not None and not 0 < args.xcp_port < 65536:
        raise BadInputError(f"--xcp-port {args.xcp_port} out of range")
    if args.save is not None:
        from daq.calibration.files import KINDS, is_parameter_file

        if not is_parameter_file(args.save):
            raise BadInputError(f"--save {args.save}: {KINDS}")
    from daq.calibration.image import is_image

    for flag, image in (("--out", args.out), ("--upload-image", args.upload_image)):
        if image is not None and not is_image(image):  # before the work, not after it as "wrote ..."
            raise BadInputError(f"{flag} {image}: an image is .hex, .s19/.s28/.s37/.srec/.mot or .bin")
    refuse_existing([args.save, args.out, args.upload_image], args.force)


def run(args: argparse.Namespace) -> int:
    from daq.a2l.database import load_a2l
    from daq.calibration.session import planned_reads, planned_writes

    _check_options(args)
    assignments = [parse_assignment(s) for s in args.set]  # a usage error before the A2L is read
    a2l = load_a2l(args.a2l)
    if args.diff:
        return _diff(args, a2l)
    writes = planned_writes(a2l, args.file, assignments)  # all checked before any write
    reads = planned_reads(a2l, [n.strip() for option in args.get for n in option.split(",") if n.strip()])
    if args.image is not None:
        return _offline(args, a2l, writes, reads)
    return _online(args, a2l, writes, reads)


def _offline(args: argparse.Namespace, a2l: A2lDatabase, writes: list, reads: list) -> int:
    """``--image``: the same reads and writes as on the ECU, in the image; a write saved as a new image."""
    from daq.calibration.epk import check_epk
    from daq.calibration.image import CalibrationImage
    from daq.calibration.memory import ImageMemory
    from daq.calibration.session import apply, save, show

    image = CalibrationImage.load(args.image, args.image_base)
    memory = ImageMemory(a2l, image)
    check_epk(a2l, [memory], force=args.force, quiet=args.quiet)
    apply(memory, writes, quiet=args.quiet)
    show(memory, reads)
    if args.save is not None:
        save(memory, args.save, f"from image {args.image.name}", quiet=args.quiet)
    if writes:
        kind = image.save(args.out)
        if not args.quiet:
            print(f"wrote {args.out} ({kind}): {len(writes)} parameters changed from {args.image.name}",
                  file=sys.stderr)
    return 0


def _endpoint(args: argparse.Namespace) -> Any:
    from daq.calibration.client import Endpoint

    return Endpoint(args.xcp, args.xcp_host, args.xcp_port, args.interface, args.channel, seed_key=args.xcp_seed_key)


def _online(args: argparse.Namespace, a2l: A2lDatabase, writes: list, reads: list) -> int:
    from daq.calibration.client import CalibrationClient
    from daq.calibration.epk import check_epk
    from daq.calibration.image import CalibrationImage
    from daq.calibration.memory import ImageMemory
    from daq.calibration.pages import describe, pages_for
    from daq.calibration.session import apply, save, show

    if args.page is not None:
        pages_for(a2l, args.page)  # the A2L must say which page that is
        _refuse_reference_writes(a2l, args.page, writes)
        if args.page == "reference" and args.download:
            raise BadInputError("--page reference --download: the reference page is read-only; an image goes to "
                                "the working page (leave out --page)")
    image = CalibrationImage.load(args.download, args.image_base) if args.download else None
    endpoint = _endpoint(args)
    with CalibrationClient(a2l, endpoint) as client:
        if writes or image is not None:  # what is written must be of the A2L's version, on the ECU too
            check_epk(a2l, ([ImageMemory(a2l, image)] if image else []) + [client], force=args.force,
                      quiet=args.quiet)
        if args.page is not None:
            client.set_page(args.page)
        pages = describe(client.pages())
        if not args.quiet:
            print(pages, file=sys.stderr)
        _transfer(args, client, image)
        apply(client, writes, quiet=args.quiet)
        show(client, reads)
        if args.save is not None:
            save(client, args.save, f"over XCP {client.endpoint.describe()}; {pages}", quiet=args.quiet)
    return 0


def _transfer(args: argparse.Namespace, client: Any, image: Any) -> None:
    """``--download IMAGE`` (checked by BUILD_CHECKSUM) and ``--upload-image OUT``."""
    from daq.calibration.image import CalibrationImage
    from daq.calibration.transfer import download, upload

    if image is not None:
        download(client, image, quiet=args.quiet)
    if args.upload_image is not None:
        target = CalibrationImage.empty(args.upload_image)
        count = upload(client, target)
        kind = target.save(args.upload_image)
        if not args.quiet:
            print(f"uploaded {count} bytes of the working page into {args.upload_image} ({kind})", file=sys.stderr)


def _dataset(args: argparse.Namespace, a2l: A2lDatabase, known: dict, spec: str, client: Any) -> tuple[Any, Any]:
    """(the dataset ``spec`` names, its memory for the EPK check or None for a parameter file)."""
    from daq.calibration.diff import from_file, from_memory
    from daq.calibration.files import is_parameter_file
    from daq.calibration.image import CalibrationImage, is_image
    from daq.calibration.memory import ImageMemory

    if spec == "ecu":
        return from_memory(client, known), client
    path = Path(spec)
    if is_image(path):
        memory = ImageMemory(a2l, CalibrationImage.load(path, args.image_base))
        return from_memory(memory, known), memory
    if is_parameter_file(path):
        return from_file(path, known), None
    raise BadInputError(f"--diff {spec}: a dataset is an image (.hex, .s19, ..., .bin), a .toml, .dcm or .cdfx "
                        f"file, or 'ecu'")


def _diff(args: argparse.Namespace, a2l: A2lDatabase) -> int:
    """Exit 0 when the two datasets hold the same parameters, 1 when any differs."""
    from contextlib import ExitStack

    from daq.calibration.diff import compare, parameters
    from daq.calibration.epk import check_epk

    with ExitStack() as stack:
        client = None
        if "ecu" in args.diff:  # pyxcp (the client's import) costs ~1 s: only when the ECU is a side
            from daq.calibration.client import CalibrationClient

            client = stack.enter_context(CalibrationClient(a2l, _endpoint(args)))
        if client is not None and args.page is not None:
            client.set_page(args.page)
        known = parameters(a2l)
        (a, memory_a), (b, memory_b) = (_dataset(args, a2l, known, spec, client) for spec in args.diff)
        memories = [memory_a] + ([memory_b] if memory_b is not memory_a else [])
        check_epk(a2l, [m for m in memories if m is not None], force=args.force, quiet=args.quiet)
    differing, compared, alone = compare(a2l, known, a, b)
    for lines in differing:
        print("\n".join(lines))
    if not args.quiet:
        only = f"; {len(alone)} held by one side only, not compared ({', '.join(alone[:5])})" if alone else ""
        verdict = f"{len(differing)} of {compared} parameters differ" if differing else \
            f"no difference in {compared} parameters"
        print(f"A: {a.label}; B: {b.label}: {verdict}{only}", file=sys.stderr)
    return 1 if differing else 0
