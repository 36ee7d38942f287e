"""``postproc batch 'runs/**/*.mf4' --out DIR``: every run's report on Dask, one Parquet table, a fleet page.

Dask and pyarrow load in ``run()``, not here: every ``postproc`` command imports this
module to register its options, and would otherwise pay ~1.5 s for them.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from coldphase.dbc_option import add_dbc_option
from coldphase.errors import BadInputError, DataError, MissingPartError
from postproc.model_options import add_model_options, model_options

if TYPE_CHECKING:
    from postproc.batch.task import BatchOptions

SHOWN_FAILURES = 10


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "batch", help="analyse many runs on Dask into one Parquet table and a fleet page",
        description="Run postproc report's analysis on every matching run, one Dask task each (a LocalCluster "
                    "of worker processes, or an existing cluster), writing DIR/results/ as runs finish (run the "
                    "same command again to resume a stopped batch), then DIR/fleet.parquet, a row per run, and "
                    "DIR/fleet.html. A run that fails gets a row with its error; the batch goes on.")
    p.add_argument("runs", nargs="+", metavar="PATTERN",
                   help="run files or quoted glob patterns ('runs/**/*.mf4'; one ending in / takes folders, "
                        "each a recording split over files: 'LOG/2F6913DB/*/'); NAME.test.toml beside each")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the table and the page")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask scheduler (tcp://HOST:8786); its workers must see the run files "
                            "at the same paths")
    where.add_argument("--workers", type=int, default=2, metavar="N",
                       help="worker processes of the LocalCluster (default 2)")
    p.add_argument("--engine", type=Path, metavar="TOML",
                   help="engine characterization for every run; default, for runs of `daq simulate` only: the "
                        "simulated vehicle's")
    add_model_options(p)
    p.add_argument("--channels", type=Path, metavar="MAP.toml|DIR",
                   help="channel map for every run, or a folder of maps, one per vehicle: DIR/VEHICLE.toml, the "
                        "vehicle as the run's test sheet names it (docs/channels.md)")
    add_dbc_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary lines")
    p.set_defaults(func=run)


def _options(args: argparse.Namespace) -> BatchOptions:
    from postproc.batch.task import BatchOptions

    if args.workers < 1:
        raise BadInputError("--workers must be at least 1")
    options = model_options(args)
    if args.engine is not None and not args.engine.is_file():
        raise BadInputError(f"engine file {args.engine} does not exist")
    engine = str(args.engine.resolve()) if args.engine is not None else None
    maps = None
    if args.channels is not None:
        from postproc.pipeline.channels import load_map

        if not args.channels.exists():
            raise BadInputError(f"channel map {args.channels} does not exist")
        for path in sorted(args.channels.glob("*.toml")) if args.channels.is_dir() else [args.channels]:
            load_map(path)  # a bad map is one line now, not an error row per run
        maps = str(args.channels.resolve())
    return BatchOptions(engine, options, maps, _databases(args.dbc))


def _databases(given: list | None) -> tuple:
    """The --dbc options with absolute paths (the workers may run elsewhere), each file read once now."""
    from coldphase.dbc_option import DbcOption
    from coldphase.dbcs import load_database

    for option in given or ():
        load_database(option.path)  # a bad database is one line now, not an error row per run
    return tuple(DbcOption(o.channel, o.path.resolve()) for o in given or ())


def _stop(signum: int, frame: object) -> None:
    """SIGTERM as Ctrl-C: the cluster is closed and the finished runs stay for a resume."""
    raise KeyboardInterrupt


def _require_dask() -> None:
    """Dask is an optional part (`coldphase[batch]`): without it, one line naming what to install."""
    try:
        import dask  # noqa: F401
        import distributed  # noqa: F401
    except ImportError as error:
        raise MissingPartError(f"postproc batch needs Dask ({error.name} is not installed): "
                               "pip install 'coldphase[batch]'") from None


def run(args: argparse.Namespace) -> int:
    _require_dask()
    from postproc.batch.cluster import open_client
    from postproc.batch.runner import run_batch
    from postproc.batch.runs import find_runs
    from postproc.batch.store import RESULTS, ResultStore
    from postproc.fleet.html import write_fleet_page
    from postproc.progress import progress_bar

    options = _options(args)
    signal.signal(signal.SIGTERM, _stop)
    runs = find_runs(args.runs)
    store = ResultStore(args.out, options)
    say = (lambda text: None) if args.quiet else (lambda text: print(text, file=sys.stderr))
    try:
        with progress_bar(not args.quiet) as report, open_client(args.scheduler, args.workers) as client:
            report(f"{len(runs)} runs", 0.0)
            result = run_batch(client, runs, store, options,
                               lambda done, todo, row: report(f"{done} of {todo} runs", done / todo))
    except KeyboardInterrupt:
        say(f"stopped: finished runs are kept in {args.out / RESULTS}; the same command resumes the batch")
        raise
    table = result.table.to_pandas()
    page = write_fleet_page(table, args.out)
    failed = table[table["status"] != "ok"]
    say(f"{len(table)} runs: {len(table) - len(failed)} analysed, {len(failed)} failed "
        f"({result.analysed} now, {result.resumed} done before); wrote {result.path}, {page}")
    for row in failed.head(SHOWN_FAILURES).itertuples():
        say(f"  {row.run_name}: {row.error}")
    if len(failed) > SHOWN_FAILURES:
        say(f"  ... and {len(failed) - SHOWN_FAILURES} more: see the error column of {result.path}")
    if len(failed) == len(table):
        raise DataError(f"none of the {len(table)} runs could be analysed; see the error column of {result.path}")
    return 0
