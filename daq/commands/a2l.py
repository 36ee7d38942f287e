"""``daq a2l info FILE`` and ``daq a2l find PATTERN --a2l FILE``: what an A2L offers for recording.

Both read the A2L as ``daq record`` does (``daq/a2l/database.py``; the first read of a file fills the
cache, so the record that follows starts at once).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from coldphase.errors import EXIT_USAGE, UserError


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "a2l", help="list an A2L's XCP events, transports and variables",
        description="What an A2L offers for `daq record --xcp`: its XCP event channels and transports "
                    "(info), and the variables whose names match a pattern (find), with type, unit, "
                    "address and default event.")
    commands = parser.add_subparsers(title="subcommands", metavar="SUBCOMMAND", required=True)
    info = commands.add_parser("info", help="events, transports and counts of an A2L",
                               description="The XCP event channels and transports of an A2L, and how many "
                                           "MEASUREMENTs, INSTANCEs and COMPU_METHODs it has.")
    info.add_argument("file", type=Path, help="the A2L file")
    info.set_defaults(func=_info)
    find = commands.add_parser("find", help="variables whose names match a pattern",
                               description="Variables (MEASUREMENTs, array elements, INSTANCE members) whose "
                                           "names match PATTERN: a glob (* ? [..]) or, without wildcards, a "
                                           "part of the name; case-insensitive.")
    find.add_argument("pattern", help="e.g. IgnAngle, 'params.*', '*[0]'")
    find.add_argument("--a2l", type=Path, required=True, help="the A2L file")
    find.add_argument("--limit", type=int, default=200, help="list at most this many (default 200)")
    find.set_defaults(func=_find)


def _info(args: argparse.Namespace) -> int:
    from daq.a2l.database import load_a2l
    from daq.a2l.listing import describe_a2l

    for line in describe_a2l(load_a2l(args.file)):
        print(line)
    return 0


def _find(args: argparse.Namespace) -> int:
    from daq.a2l.database import load_a2l
    from daq.a2l.listing import find_variables, variable_table

    if args.limit < 1:  # 0 listed nothing and said no variable matched; -1 dropped the last one
        raise UserError("--limit must be at least 1", EXIT_USAGE)
    a2l = load_a2l(args.a2l)
    found, more = find_variables(a2l, args.pattern, args.limit)
    if not found:
        print(f"no variable of {args.a2l.name} matches {args.pattern!r}")
        return 0
    for line in variable_table(a2l, found):
        print(line)
    if more:
        print(f"... and {more} more: narrow the pattern or raise --limit")
    return 0
