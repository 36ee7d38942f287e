"""``postproc report RUN --out DIR``: the paper's cold-phase analysis as HTML, JSON and CSV.

The analysis loads in ``run()``: every ``postproc`` command imports this module to register
its options, and ``--help`` must not pay for numpy, pandas, scipy and matplotlib.
"""

from __future__ import annotations

import argparse
import atexit
import gc
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from coldphase.dbc_option import add_dbc_option
from coldphase.errors import BadInputError, DiskFullError
from coldphase.output_options import add_force_quiet, refuse_existing, same_file
from postproc.cycle_options import add_cycle_options, cycle_of
from postproc.model_options import add_model_options, model_options

if TYPE_CHECKING:
    from postproc.figure_worker import FigureDrawers


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report", help="explain the cold-phase fuel penalty of an FTP-75, WLTC or other cycle's run",
        description="Find the cold test and its hot repeat in a run (FTP-75: phase 1 and phase 3; a WLTC and "
                    "the next one), split the cold test's extra fuel, in all and phase by phase, into "
                    "lubricant, catalyst ignition, catalyst EVVT and engine hardware (Rovai & Mady 2024), and "
                    "write DIR/report.html, DIR/summary.json and CSVs of the aligned time series.")
    p.add_argument("run", type=Path, help="the run (.mcap or .mf4, or a CAN log: .blf, .asc, .trc, candump .log; or a "
                                          "folder of one recording's split files, a CANedge session: joined in "
                                          "time order); its NAME.test.toml beside it holds the bags")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="directory for the report")
    p.add_argument("--ecu", type=Path, metavar="FILE",
                   help="the ECU's variables in a second file (INCA or CANape .mf4, .mcap), its clock aligned on "
                        "the run's engine speed (docs/can-logs.md)")
    p.add_argument("--hot", type=Path, metavar="RUN",
                   help="the hot phase's own file (or folder), when it is not in RUN")
    add_cycle_options(p)
    p.add_argument("--engine", type=Path, metavar="TOML",
                   help="engine characterization (docs/engine-file.md); default, for a run of `daq simulate` only: "
                        "the simulated vehicle's")
    add_model_options(p)
    p.add_argument("--channels", type=Path, metavar="MAP.toml",
                   help="channel map: the file's channel names and units -> the contract's (docs/channels.md)")
    add_dbc_option(p)
    p.add_argument("--validate-against", type=Path, metavar="RUN",
                   help="the same test recorded with catalyst heating off (daq calibrate --set CatHeatEnable=0): "
                        "the catalyst rows against the measured difference of the two cold phases")
    add_force_quiet(p, "DIR's report.html and summary.json")
    p.set_defaults(func=run, imports_can_itself=True)


@contextmanager
def _no_cyclic_collection() -> Iterator[None]:
    """Python's cyclic garbage collector paused while one report imports its libraries, computes and draws: its
    ~400 passes, nearly all over the objects numpy, pandas, scipy and matplotlib create as they load, cost 0.3 s
    of a 5 s report and free nothing that would not be freed when the process ends (some 25 MB of 300).
    Reference counting still frees everything else at once, and every file is closed where it is written; a
    caller's setting comes back afterwards. At the exit of the process, objects still alive are not finalized
    by a last pass (Python promises no ``__del__`` for them anyway)."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()  # with unfreeze: what the report made moves to the oldest generation, or the first young
        gc.unfreeze()  # pass after enable() would walk all of it (0.2 s)
        if was_enabled:
            gc.enable()
        atexit.unregister(gc.freeze)  # once, however often a caller reports
        atexit.register(gc.freeze)  # and the process' last full pass at its exit is skipped (0.2 s more)


def run(args: argparse.Namespace) -> int:
    with _no_cyclic_collection():
        return _report(args)


def _report(args: argparse.Namespace) -> int:
    refuse_existing([args.out / "report.html", args.out / "summary.json"], args.force)
    if args.validate_against is not None and same_file(args.validate_against, args.run):  # a difference of 0 unsaid
        raise BadInputError(f"--validate-against {args.validate_against} is the run itself: give the same test "
                            "recorded with catalyst heating off")
    from postproc.figure_worker import FigureDrawers
    from coldphase.lean_imports import import_can_without_mf4, import_pandas_without_pyarrow

    drawers = FigureDrawers()  # forked once pandas and the result's types are in: they import matplotlib while
    # this process imports the rest of the analysis
    import_can_without_mf4()  # after the fork (imports_can_itself): a drawer needs neither python-can nor cantools
    import_pandas_without_pyarrow()
    try:
        return _analyse_and_write(args, drawers)
    finally:
        drawers.stop()


def _analyse_and_write(args: argparse.Namespace, drawers: FigureDrawers) -> int:
    from coldphase import dbcs
    from postproc.config import AnalysisConfig
    from postproc.pipeline import channels
    from postproc.run import analyse
    from postproc.progress import progress_bar
    from postproc.report.html import figure_names, write_html
    from postproc.report.summary import write_csvs, write_summary

    config = AnalysisConfig(engine_path=args.engine, hot_path=args.hot, ecu_path=args.ecu, cycle=cycle_of(args),
                            channel_map=channels.map_at(args.channels), dbc=dbcs.checked(args.dbc),
                            options=model_options(args))
    with progress_bar(not args.quiet) as report:
        outcome = analyse(args.run, config, progress=report, validate_against=args.validate_against,
                          derived=lambda facts, derived: drawers.early(facts, derived, figure_names))
        report("writing the report", 1.0)
        drawers.draw(outcome, figure_names(outcome))
        try:
            args.out.mkdir(parents=True, exist_ok=True)
            written = [write_summary(outcome, args.out), *write_csvs(outcome, args.out)]
            written.insert(0, write_html(outcome, args.out, drawers.collect()))
        except OSError as error:
            raise DiskFullError(f"cannot write the report into {args.out}: {error.strerror or error}") from None
    if not args.quiet:
        s = outcome.derived.shares_pct
        what = "cold phase" if outcome.analysis.cycle.name == "ftp75" else "cold test"
        print(f"{what} +{s['measured']:.1f} % (bags), model +{s['model_total']:.1f} %: lubricant "
              f"{s['lubricant']:+.1f}, catalyst ignition {s['catalyst_ignition']:+.1f}, catalyst evvt "
              f"{s['catalyst_evvt']:+.1f}, engine hardware {s['engine_hardware']:+.1f} pt", file=sys.stderr)
        if outcome.validation is not None:
            from postproc.validate import line
            print(line(outcome.validation), file=sys.stderr)
        print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    return 0
