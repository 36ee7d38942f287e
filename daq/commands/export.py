"""``daq export RUN --to foxglove|csv|parquet|mf4 OUT``: a run in the tools people already use (docs/export.md)."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from coldphase.dbc_option import add_dbc_option
from coldphase.progress_line import ProgressLine

FORMATS = ("foxglove", "csv", "parquet", "mf4")


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export", help="a run as Foxglove-plottable MCAP, or decoded signals as CSV, Parquet or MF4",
        description="Decode a run's CAN frames with its DBC (or the car's own, --dbc) and take its ECU variables, "
                    "then write them for another tool: --to foxglove writes an MCAP with one message per sample on "
                    "a topic per CAN message and XCP raster (/vehicle/EMS_1, /ecu/10ms) and a Foxglove layout "
                    "beside it; csv, parquet and mf4 write the decoded signals with their units.")
    p.add_argument("run", type=Path, help="the run file (.mcap or .mf4, a CAN log, or a folder of one "
                                          "recording's split files)")
    p.add_argument("out", type=Path, help="OUT.mcap (foxglove), OUT.csv, OUT.parquet or OUT.mf4")
    p.add_argument("--to", required=True, metavar="FORMAT", help=f"one of {', '.join(FORMATS)}")
    p.add_argument("--signals", metavar="A,B", help="only these signals (DBC signal or ECU variable names)")
    p.add_argument("--raster", metavar="T", help="resample onto one raster (10ms, 100ms, 1s; csv, parquet, mf4); "
                                                 "default: the samples as recorded")
    p.add_argument("--start", type=float, metavar="S", help="from S seconds after the run's start")
    p.add_argument("--end", type=float, metavar="S", help="up to S seconds after the run's start")
    add_dbc_option(p)
    p.add_argument("--force", action="store_true", help="replace OUT if it exists (never the run itself)")
    p.add_argument("--quiet", action="store_true", help="no progress and no summary")
    p.set_defaults(func=run)


def _progress(line: ProgressLine, quiet: bool) -> Callable[[int], Callable[[int], None]]:
    """Given the samples to write, the step that shows the share written so far on ``line``."""
    def start(total: int) -> Callable[[int], None]:
        done = [0]

        def step(samples: int) -> None:
            done[0] += samples
            if not quiet and total:
                line.show(f"  exporting {min(100.0, 100.0 * done[0] / total):5.1f} %")
        return step
    return start


def run(args: argparse.Namespace) -> int:
    from coldphase import dbcs
    from daq.export.output import check_out, replaced_atomically
    from daq.export.selection import Selection, parse_raster, parse_signals
    from daq.export.writers import ExportRequest, export

    fmt = args.to.lower()
    check_out(args.run, args.out, fmt, args.force)
    raster_s = parse_raster(args.raster)
    if raster_s is not None and fmt == "foxglove":
        from daq.export.selection import usage_error
        raise usage_error("--raster: a Foxglove export keeps every sample as recorded; resample in csv, parquet or mf4")
    selection = Selection(parse_signals(args.signals), args.start, args.end)
    started = time.monotonic()
    request = ExportRequest(args.run, args.out, fmt, selection, raster_s, dbcs.checked(args.dbc))
    with ProgressLine(transient=True) as line, replaced_atomically(args.out) as tmp:
        summary = export(request, tmp, _progress(line, args.quiet))
    if not args.quiet:
        for note in summary.notes:
            print(f"note: {note}", file=sys.stderr)
        print(f"wrote {args.out}: {summary.text} in {time.monotonic() - started:.1f} s")
        for extra in summary.extra_files:
            print(f"wrote {extra}")
    return 0
