"""``--force`` and ``--quiet``, the same on every command that writes a file.

Without ``--force`` an existing output is refused in one line (exit 3, bad input) before any work,
so a rerun never replaces a recording, a report or a fit by accident; ``--quiet`` means no progress
and no summary lines (what a command was asked to print, e.g. ``--get``, still comes).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path

from coldphase.errors import BadInputError


def add_force(parser: argparse.ArgumentParser, what: str) -> None:
    """``what`` names the outputs, for the help."""
    parser.add_argument("--force", action="store_true", help=f"overwrite {what} if it exists")


def add_force_quiet(parser: argparse.ArgumentParser, what: str) -> None:
    add_force(parser, what)
    parser.add_argument("--quiet", action="store_true", help="no progress and no summary lines")


def refuse_existing(paths: Iterable[Path | None], force: bool, inputs: Iterable[Path | None] = ()) -> None:
    """The first of ``paths`` that exists, unless ``force``: one line naming it. An output that is one of the
    command's ``inputs`` (the run itself: --json onto it once replaced a recording, even with --force) or
    another of its outputs (one file would hold the last written) is refused whatever ``force`` says."""
    given = [path for path in paths if path is not None]
    sources = [path for path in inputs if path is not None]
    seen = list(sources)
    for path in given:
        same = next((other for other in seen if same_file(path, other)), None)
        if same is not None:
            what = "an input of this command" if same in sources else "another output of this command"
            raise BadInputError(f"{path} is {what}: give each output a file of its own")
        seen.append(path)
    for path in given:
        if path.exists() and not force:
            raise BadInputError(f"{path} exists: give --force to overwrite it")


def same_file(a: Path, b: Path) -> bool:
    """The same file (through links, or by its resolved path where either does not exist yet)."""
    try:
        return a.samefile(b)
    except OSError:
        return a.resolve() == b.resolve()
