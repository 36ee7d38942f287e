"""What the ``daq`` and ``postproc`` entry points share: subcommand discovery and error reporting.

Like cantools' ``subparsers/``, each subcommand is one module in a ``commands`` package
that exports ``add_subparser(subparsers)``; adding a command touches no other file.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from types import ModuleType

from coldphase.errors import EXIT_INTERRUPTED, UserError
from coldphase.lean_imports import import_can_without_mf4

EXIT_BROKEN_PIPE = 141  # what a shell reports for a command ended by SIGPIPE (128 + 13)


def build_parser(prog: str, description: str, commands: ModuleType,
                 argv: list[str] | None = None) -> argparse.ArgumentParser:
    """Every subcommand's parser, or only the one ``argv`` (the command line) names: its module alone is
    imported, so a command does not pay for the others' imports (``daq record``'s sources, for an export)."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    names = sorted(m.name for m in pkgutil.iter_modules(commands.__path__))
    chosen = _named_command(names, argv or [])
    for name in [chosen] if chosen else names:
        module = importlib.import_module(f"{commands.__name__}.{name}")
        module.add_subparser(subparsers)
    return parser


def _named_command(names: list[str], argv: list[str]) -> str | None:
    """The command module the first argument names (``fit-friction`` is ``fit_friction``), if it is one;
    otherwise (no command, an option first, a typo) None: all are registered, for argparse's help or error."""
    if not argv or argv[0].startswith("-"):
        return None
    name = argv[0].replace("-", "_")
    return name if name in names else None


def one_blas_thread() -> None:
    """OpenBLAS (numpy's and scipy's, each its own) to run on the calling thread only, unless the user says
    otherwise: its pool of a thread a core starts with the import and spins, waiting for work, after it and after
    every call: ~0.1 s of CPU per import on the other core, which ``daq record``'s writer or ``postproc report``'s
    figure drawers need. The matrices here are small (a residual fit's 50 x 10), where the pool wins nothing.
    Read by OpenBLAS when it loads, so set before numpy is imported (no command's parser imports it)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def run(prog: str, description: str, commands: ModuleType, argv: list[str] | None = None) -> int:
    """Parse, dispatch to the subcommand's ``func(args)``, and turn user errors into one line. A command whose
    parser sets ``imports_can_itself`` loads python-can when it is ready to (``postproc report`` forks its figure
    drawers first, which never need it)."""
    if argv is None:  # the `daq`/`postproc` process itself, not a caller's (a test's, a notebook's)
        one_blas_thread()
    parser = build_parser(prog, description, commands, sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    if argv is None and not getattr(args, "imports_can_itself", False):  # the `daq`/`postproc` process itself:
        import_can_without_mf4()  # MF4 goes through asammdf's own API, so python-can loads without its MF4 logger
    try:
        return int(args.func(args) or 0)
    except UserError as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # `postproc channels RUN | head`: the reader has what it wanted. Python's own exit would
        # flush stdout into the closed pipe again and print a traceback, so stdout goes nowhere now.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
