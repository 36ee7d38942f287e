"""``postproc channels RUN [--channels MAP] [--json]``: what a run holds and what the analysis will read of it.

The analysis loads in ``run()``: every ``postproc`` command imports this module to register
its options, and ``--help`` must not pay for numpy, pandas, scipy and matplotlib.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from coldphase.dbc_option import add_dbc_option


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "channels", help="list a run's channels, the contract name each resolves to, and what the analysis misses",
        description="Every channel of the run (DBC signals decoded from its frames, ECU and bench channels) with "
                    "its unit, rate and source; which contract name each is read as, directly or through a channel "
                    "map (docs/channels.md); and what the analysis will go without.")
    p.add_argument("run", type=Path, help="the run (.mcap, .mf4, or a CAN log: .blf, .asc, .trc, candump .log; "
                                          "or a folder of one recording's split files)")
    p.add_argument("--channels", type=Path, metavar="MAP.toml",
                   help="channel map: the file's channel names and units -> the contract's")
    add_dbc_option(p)
    p.add_argument("--json", action="store_true", help="the same as JSON on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from coldphase import dbcs
    from postproc.pipeline import channels
    from postproc.pipeline.inventory import inventory
    from postproc.pipeline.reading import Reading

    found = inventory(args.run, Reading(dbcs.checked(args.dbc), channels.map_at(args.channels)))
    if args.json:
        print(json.dumps(found.as_dict(), indent=1))
        return 0
    _print_table(found)
    return 0


SHOWN_IDS = 8


def _ids(unknown: dict[int, int]) -> str:
    shown = ", ".join(f"0x{i:X} ({n})" for i, n in list(unknown.items())[:SHOWN_IDS])
    return shown + (" ..." if len(unknown) > SHOWN_IDS else "")


def _print_frames(found) -> None:
    """The frames as the databases saw them: how many, on which channel, and why some gave no sample."""
    frames = found.frames
    if frames is None:
        return
    per_channel = ", ".join(f"channel {c}: {n}" for c, n in frames.per_channel.items())
    print(f"{found.path.name}: {frames.total} CAN frames ({per_channel}), decoded with {frames.databases}")
    unknown = sum(frames.unknown_ids.values())
    if not frames.messages:
        print(f"none of its {frames.total} CAN frames is a message of {frames.databases} "
              f"({len(frames.unknown_ids)} ids: {_ids(frames.unknown_ids)}): another vehicle's log? "
              "give its database with --dbc FILE")
        return
    for m in frames.messages:
        if m.why:
            print(f"  0x{m.frame_id:X} {m.message}: {m.frames} frames, {m.samples} samples: {m.why}")
    if unknown:
        print(f"  {unknown} frames of {len(frames.unknown_ids)} ids are no message of it: {_ids(frames.unknown_ids)}")


def _print_table(found) -> None:
    from rich.console import Console
    from rich.table import Table

    for note in found.notes:
        print(f"note: {note}")
    _print_frames(found)
    table = Table(title=f"{found.path.name}: {len(found.rows)} channels")
    for column in ("channel", "contract name", "unit", "-> unit", "rate Hz", "samples", "source"):
        table.add_column(column, justify="right" if column in ("rate Hz", "samples") else "left")
    for r in found.rows:
        table.add_row(r.channel, r.contract or "-", r.unit or "-", r.contract_unit or "-" if r.contract else "",
                      "-" if r.rate_hz is None else f"{r.rate_hz:g}", str(r.samples), r.source)
    console = Console(width=160)
    console.print(table)
    for entry in found.unmatched:
        print(f"channel map: {entry} matches no channel", file=sys.stdout)
    for entry in found.ambiguous:
        print(f"channel map: {entry} matches several channels", file=sys.stdout)
    if found.missing:
        print("the analysis will miss:")
        for name, what in found.missing.items():
            print(f"  {name}: {what}")
    else:
        print("every signal the analysis reads is there")
