"""``daq record``: record a CAN bus (any python-can backend) into a self-contained MCAP or MDF 4 run file."""

from __future__ import annotations

import argparse
import logging
import math
import shlex
import signal
import socket
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Any

from coldphase.errors import BadInputError, DeviceError, EXIT_INTERRUPTED, os_reason
from coldphase.runfile.base import journal_path, parse_test_toml
from coldphase.stop_signals import SignalStop
from daq.live import options as live_options
from daq.sources.xcp import options as xcp_options

# SIGHUP (the terminal closed) is POSIX's: Windows has Ctrl-C and SIGTERM only
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "record", help="record a CAN bus into a run file (.mcap or .mf4)",
        description="Record every frame of a CAN bus with its receive time into a run file that also holds "
                    "the DBC, the test metadata and the recorder's version. The bus is python-can's: "
                    "--interface/--channel, or a python-can configuration file (--config), so socketcan, pcan, "
                    "kvaser, vector, slcan, virtual and udp_multicast all work. Stop with Ctrl-C or SIGTERM; "
                    "the file is closed cleanly (exit status 130), or after --duration (exit status 0). "
                    "XCP on Ethernet (--xcp udp|tcp) records without a bus when no interface is named.")
    bus = p.add_argument_group("bus")
    bus.add_argument("--interface", help="python-can interface: socketcan, udp_multicast, pcan, kvaser, vector, ...")
    bus.add_argument("--channel", action="append", default=[], metavar="C",
                     help="channel (vcan0, can1, PCAN_USBBUS1, a multicast group, ...); repeat to record several "
                          "buses into one file, numbered 0, 1, ... in order")
    bus.add_argument("--bitrate", type=int, help="bit rate in bit/s, for interfaces that set it (not socketcan)")
    bus.add_argument("--fd", action="store_true", help="open the bus in CAN FD mode")
    bus.add_argument("--config", type=Path, metavar="FILE",
                     help="python-can configuration file ([default] interface = ..., channel = ..., and any "
                          "backend option); command-line options win")
    bus.add_argument("--context", metavar="SECTION", help="section of --config to use (default: [default])")
    p.add_argument("--dbc", type=Path, help="the vehicle's DBC: embedded in the file, and what the frames are "
                                             "checked against (DLC, checksums, alive counters, unknown ids)")
    p.add_argument("--out", type=Path, required=True, help="runs/NAME.mcap or runs/NAME.mf4")
    p.add_argument("--test", type=Path, metavar="NAME.test.toml", help="test metadata to embed in the file")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument("--time-scale", type=float, default=1.0, metavar="N",
                   help="the source runs N times faster than real time (a simulator with --speedup N); "
                        "stored in the file for the post-processor")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.add_argument("--quiet", action="store_true", help="no live view and no summary (for scripts)")
    xcp_options.add_arguments(p)
    live_options.add_arguments(p, "NAME.layout.json beside --out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from coldphase.codec import load_dbc
    from coldphase.runfile import Flushing, open_writer
    from daq.export.layout import layout_path
    from daq.live import attach as live
    from daq.live.topics import planned_sources
    from daq.recorder.checks import FrameChecker
    from daq.recorder.session import Recorder
    from daq.sources.base import Source
    from daq.sources.can.source import CanSource

    _check_numbers(args)
    # python-can logs what it raises too (and retries would repeat it every second); the
    # errors reach the user as one line, and the run file as events.
    logging.getLogger("can").addHandler(logging.NullHandler())
    logging.getLogger("can").propagate = False
    buses, no_bus = _buses(args)
    db = load_dbc(args.dbc) if args.dbc is not None else None
    test_toml = _test_metadata(args.test)
    _check_out(args.out, args.force)
    # XCP first: a slave that does not answer fails in start() before any CAN frame is written.
    base = buses[0] if buses else None
    xcp = xcp_options.source_from_args(args, can_interface=base.interface if base else None,
                                       can_channel=base.channel if base else None,
                                       can_options=base.options if base else None,
                                       test_sheet=parse_test_toml(test_toml, str(args.test)) if test_toml else None)
    if no_bus is not None and (xcp is None or xcp.config.transport == "can"):
        raise no_bus  # XCP on Ethernet is the one thing recorded without a CAN bus
    # the live view's topics are all known now (the DBC's messages, the XCP plan's rasters); the XCP
    # source has read its A2L but not yet contacted the slave
    server = live.start(args, db, layout_path(args.out), "coldphase daq record", _say(args.quiet),
                        planned_sources(xcp.plan) if xcp is not None else ())
    a2l = _read_text(args.a2l, "A2L") if xcp is not None else None
    sources: list[Source] = [xcp] if xcp is not None else []
    try:
        for index, bus in enumerate(buses):
            sources.append(CanSource(bus, index))
        writer = open_writer(args.out, dbc=args.dbc, test_toml=test_toml, a2l=a2l, flushing=Flushing(fsync=True),
                             recorder=_recorder_info(args, buses))
    except BaseException:
        for source in sources:
            source.stop()  # a source never started closes what it opened
        if server is not None:
            server.close()
        raise
    with SignalStop(STOP_SIGNALS) as stop, live.closing(server):
        recorder = Recorder(writer, sources, FrameChecker(db, restart_s=1.0 / args.time_scale),
                            duration_s=args.duration, xcp=_xcp_tally(xcp))
        target = ", ".join(b.describe() for b in buses) or ", ".join(s.describe() for s in sources)  # the ECU alone
        with _view(args, target, db) as view:
            live.hook(recorder, view, server)
            try:
                result = recorder.run(stop.event)
            except (DeviceError, BadInputError):  # an XCP slave silent or not the A2L's ECU: no file of nothing
                if recorder.loop.frames_written == 0:
                    writer.discard()
                raise
        if not args.quiet:
            _summary(args.out, result, stop.stopped_by, can=bool(buses))
        return EXIT_INTERRUPTED if stop.stopped_by else 0


def _say(quiet: bool) -> Any:
    return (lambda line: None) if quiet else (lambda line: print(line, file=sys.stderr, flush=True))


def _buses(args: argparse.Namespace) -> tuple[list[Any], BadInputError | None]:
    """The CAN buses to record, or none and the reason when nothing names an interface."""
    from daq.sources.can.bus import NoInterfaceError, resolve

    try:
        base = resolve(args.interface, args.channel[0] if args.channel else None, bitrate=args.bitrate,
                       fd=args.fd, config_file=args.config, context=args.context)
    except NoInterfaceError as error:
        if args.channel:
            raise
        return [], error
    return [base] + [base.on_channel(c) for c in args.channel[1:]], None


def _check_numbers(args: argparse.Namespace) -> None:
    """``not x > 0`` and ``isfinite``: NaN compares false both ways, and a NaN or infinite --duration once never
    stopped, an infinite --time-scale was stored, a NaN one a traceback."""
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise BadInputError("--duration must be positive and finite (seconds)")
    if not (args.time_scale > 0 and math.isfinite(args.time_scale)):
        raise BadInputError("--time-scale must be positive and finite")
    if args.bitrate is not None and args.bitrate <= 0:
        raise BadInputError("--bitrate must be a positive number of bit/s")
    if args.out.suffix.lower() not in (".mcap", ".mf4", ".mdf"):
        raise BadInputError(f"--out {args.out}: the run file must end in .mcap or .mf4")


def _test_metadata(path: Path | None) -> str | None:
    if path is None:
        return None
    text = _read_text(path, "test metadata")
    parse_test_toml(text, str(path))
    return text


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise BadInputError(f"cannot read {what} {path}: {getattr(error, 'strerror', None) or error}") from None


def _check_out(path: Path, force: bool) -> None:
    """Never overwrite a recording by accident, nor the journal a killed recorder left."""
    journal = journal_path(path)
    if journal.exists():
        raise BadInputError(f"{journal} is left from an interrupted recording: run `daq recover {path}` first")
    if path.exists() and not force:
        raise BadInputError(f"{path} exists: give --force to overwrite it, or another --out")
    if path.is_dir():
        raise BadInputError(f"--out {path} is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BadInputError(f"cannot create {path.parent}: {os_reason(error)}") from None


def _recorder_info(args: argparse.Namespace, buses: list[Any]) -> dict[str, str]:
    own = version("coldphase")
    return {"name": "coldphase daq record", "recorder": f"coldphase daq record {own}", "version": own,
            "command": shlex.join(["daq", *sys.argv[1:]]) if sys.argv[1:2] == ["record"] else "daq record",
            "time_scale": f"{args.time_scale:g}", "host": socket.gethostname(),
            "buses": "; ".join(f"{i}: {b.describe()}" for i, b in enumerate(buses))}


def _view(args: argparse.Namespace, target: str, db: Any) -> Any:
    from contextlib import nullcontext

    from daq.recorder.live_view import LiveView, PlainProgress

    if args.quiet:
        return nullcontext(None)
    if sys.stderr.isatty():
        return LiveView(target, args.out, db)
    return PlainProgress()


def _xcp_tally(xcp: Any) -> Any:
    """What the terminal tells of the ECU: its events as planned (losses are countable on cyclic ones)."""
    from daq.recorder.xcp_tally import XcpTally

    if xcp is None:
        return None
    return XcpTally(xcp.endpoint, {p.event.name: p.event.cycle_ns > 0 for p in xcp.plan})


def _summary(path: Path, result: Any, stopped_by: list[str], can: bool) -> None:
    """The CAN line (a recording of the ECU alone has no frames to speak of) and the XCP line."""
    from daq.recorder.xcp_tally import summary_line

    why = f"stopped by {stopped_by[0]}" if stopped_by else f"stopped after {result.elapsed_s:.1f} s"
    size = path.stat().st_size if path.exists() else 0
    where = f"in {result.elapsed_s:.1f} s to {path} ({size / 1e6:.1f} MB), {why}"
    if can or result.xcp is None:
        quality = result.quality
        messages = quality["messages"].values()
        invalid = sum(m["checksum_failures"] + m["wrong_dlc"] for m in messages)
        lost = sum(m["frames_lost"] for m in messages)
        print(f"recorded {result.frames} frames {where}: {result.dropped} dropped by the kernel, {invalid} invalid, "
              f"{lost} lost per alive counters, {len(quality['unknown_ids'])} unknown ids", file=sys.stderr)
    else:
        print(f"recorded {result.xcp.total_samples} XCP samples {where}", file=sys.stderr)
    if result.xcp is not None:
        print(summary_line(result.xcp), file=sys.stderr)
