"""``postproc residual RUN``: what the paper's model leaves of the measured curve, and what explains it.

The analysis loads in ``run()``: every ``postproc`` command imports this module to register
its options, and ``--help`` must not pay for numpy, pandas, scipy and matplotlib.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from coldphase.dbc_option import add_dbc_option
from coldphase.errors import EXIT_USAGE, DataError, DiskFullError, UserError
from coldphase.output_options import add_force, refuse_existing
from postproc.model_options import add_model_options, model_options
from postproc.residual.thresholds import (ADD_BAR, MAX_ABSORBED_PCT, MAX_DRIFT, MAX_FINAL_PCT, MAX_LOOKALIKE, MAX_MOVE,
                                          MAX_RMS_PCT, MAX_WINDOW, LoopOptions)

if TYPE_CHECKING:
    from postproc.residual.result import ResidualResult
    from postproc.results.analysis import TableRow


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "residual", help="find the residual the paper's model leaves and the effects that explain it",
        description="Measured (ECU fuel scaled to the bags) minus the paper's model over the cold phase; a library "
                    "of effects the model lacks (cold enrichment, alternator recharge, converter slip, raised idle, "
                    "transmission oil drag, crankcase fuel vapour), fitted jointly with the model's own open "
                    "readings, each chosen only when it lowers the out-of-sample error enough or its own signals "
                    "show it; the residual before and after. `postproc report` includes it.")
    p.add_argument("run", type=Path, help="the run (.mcap or .mf4, a CAN log, or a folder of one recording's "
                                          "split files); its NAME.test.toml beside it holds the bags")
    p.add_argument("--hot", type=Path, metavar="RUN",
                   help="the hot phase's own file (or folder), when it is not in RUN")
    p.add_argument("--engine", type=Path, metavar="TOML", help="engine characterization (default, for a run of "
                                                               "`daq simulate` only: the simulated vehicle's)")
    add_model_options(p)
    p.add_argument("--channels", type=Path, metavar="MAP.toml",
                   help="channel map: the file's channel names and units -> the contract's (docs/channels.md)")
    add_dbc_option(p)
    p.add_argument("--min-gain", type=float, default=ADD_BAR, metavar="SHARE",
                   help="share of the out-of-sample error one more candidate must remove to enter "
                        f"(default {ADD_BAR:g})")
    p.add_argument("--max-rms", type=float, default=MAX_RMS_PCT, metavar="PT",
                   help=f"RMS of the residual left, in points of the hot bag, above which it is unexplained "
                        f"(default {MAX_RMS_PCT:g})")
    p.add_argument("--max-final", type=float, default=MAX_FINAL_PCT, metavar="PT",
                   help=f"end-of-phase residual left above which it is unexplained (default {MAX_FINAL_PCT:g})")
    p.add_argument("--max-absorbed", type=float, default=MAX_ABSORBED_PCT, metavar="PT",
                   help="points of the cold excess the model's fitted readings may take beyond the central reading "
                        "before an effect outside the library is suspected (default: no pt bar, --max-move judges "
                        "the move)")
    p.add_argument("--max-move", type=float, default=MAX_MOVE, metavar="X",
                   help="the readings' move beyond the central one in units of the 95 %% half-width Table 1's rows "
                        "leave it, above which an effect outside the library is suspected "
                        f"(default {MAX_MOVE:g})")
    p.add_argument("--max-drift", type=float, default=MAX_DRIFT, metavar="X",
                   help="drift of what is left (its cumulative's largest excursion in units of its noise) above "
                        f"which an effect outside the library is suspected (default {MAX_DRIFT:g})")
    p.add_argument("--max-window", type=float, default=MAX_WINDOW, metavar="X",
                   help="where the engine file lacks something: how far a probe while the ECU heats the catalyst "
                        "lowers the bins' error beside the readings (in units of their noise) above which an effect "
                        f"outside the library is suspected (default {MAX_WINDOW:g})")
    p.add_argument("--max-lookalike", type=float, default=MAX_LOOKALIKE, metavar="X",
                   help="in a run flagged as holding an effect outside the library: how far splitting an added "
                        "candidate at the catalyst-heating window lowers the bins' error (in units of their noise) "
                        "above which its fuel there is not its own: withdrawn, or named not separable from the "
                        f"outside effect (default {MAX_LOOKALIKE:g})")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the result (summary.json's 'residual')")
    p.add_argument("--csv", type=Path, metavar="FILE", help="also write the residual curves per row")
    add_force(p, "--json and --csv")
    p.add_argument("--quiet", action="store_true", help="no progress, no summary line (the result still prints)")
    p.set_defaults(func=run)


POSITIVE_BARS = {"max_rms": "points of the hot bag", "max_final": "points of the hot bag",
                 "max_absorbed": "points of the hot bag", "max_drift": "a multiple of the noise of what is left",
                 "max_move": "a multiple of the rows' 95 % half-width",
                 "max_window": "a multiple of the bins' noise variance",
                 "max_lookalike": "a multiple of the bins' noise variance"}  # option -> the unit its message names


def _check(args: argparse.Namespace) -> None:
    """The bars are options: one out of range is a usage error (exit 2), as argparse's own are."""
    if not 0.0 < args.min_gain < 1.0:
        raise UserError("--min-gain must be between 0 and 1 (a share of the out-of-sample error)", EXIT_USAGE)
    for name, unit in POSITIVE_BARS.items():
        if not getattr(args, name) > 0.0:
            raise UserError(f"--{name.replace('_', '-')} must be positive ({unit})", EXIT_USAGE)


def _print(r: ResidualResult, table: list[tuple[str, TableRow]]) -> None:
    before, after = r.before, r.after
    print(f"residual (measured - paper's model, % of the hot bag): RMS {before.rms_pct:.2f} -> {after.rms_pct:.2f} pt, "
          f"end of phase {before.final_pct:+.2f} -> {after.final_pct:+.2f} pt")
    print(f"  of which Table 1's operating-points row {r.operating_points_pct:+.2f} pt (the joint fit reads it as the "
          "model's)")
    top = sorted(r.reading.items(), key=lambda kv: -kv[1])[:3]
    print("  its reading, fitted with the effects: " + ", ".join(f"{k} {v:.2f}" for k, v in top if v > 1e-3)
          + "; rows then " + ", ".join(f"{k} {v:+.2f}" for k, v in r.reading_shares_pct.items()) + " pt")
    print(f"  the readings took {r.absorbed_pct:+.2f} pt beyond the central one, {r.absorbed_move:.2f} x the 95 % "
          f"half-width Table 1's rows leave it (bar {r.max_move:g}); what is left drifts {r.drift:.2f} x its noise "
          f"(bar {r.max_drift:g})")
    if r.window is not None:
        print(f"  while the ECU heats the catalyst ({r.window.seconds:.0f} s) what is left holds "
              f"{r.window.share_pct:+.2f} pt the readings beside it cannot place, {r.window.statistic:.1f} x the bins' "
              f"noise (bar {r.max_window:g}" + (", where the engine file lacks something)" if r.lack_sigma_g > 0
                                                  else "; not judged: the engine file lacks nothing)"))
    for note in r.notes:
        print(f"  evidence: {note}")
    for e in r.added:
        print(f"  + {e.candidate.name}: {e.candidate.coefficient} = {e.coefficient:.3f} +- {e.sigma:.3f} "
              f"({e.reading}); share {e.share_text()}")
    for o in r.outcomes:
        if o.status != "added":
            print(f"  - {o.candidate.name}: {o.status}: {o.reason}")
    print("unexplained residual:" if r.unexplained else "explained: what is left is within the tolerances "
          f"({r.max_rms_pct:g} pt RMS, {r.max_final_pct:g} pt at the end) and the readings within their bar")
    for sentence in r.absorbed_where:
        print(f"  the readings moved: {sentence}")
    for sentence in r.shape:
        print(f"  {sentence}")
    print("Table 1 with the loop's effects:")
    for label, row in table:
        print(f"  {label:<62} {row.fuel_g:8.1f} g {row.increase_pct:+7.2f} %  {row.note}")


def run(args: argparse.Namespace) -> int:
    from coldphase import dbcs
    from postproc.config import AnalysisConfig
    from postproc.pipeline import channels
    from postproc.run import analyse
    from postproc.progress import progress_bar
    from postproc.report.labels import row_label

    _check(args)
    refuse_existing([args.json, args.csv], args.force, inputs=[args.run, args.hot, args.channels, args.engine])
    config = AnalysisConfig(engine_path=args.engine, hot_path=args.hot, channel_map=channels.map_at(args.channels),
                            dbc=dbcs.checked(args.dbc),
                            options=model_options(args),
                            loop=LoopOptions(args.min_gain, args.max_rms, args.max_final, args.max_absorbed,
                                             args.max_drift, args.max_move, args.max_window, args.max_lookalike))
    with progress_bar(not args.quiet) as report:
        outcome = analyse(args.run, config, progress=report)
        result = outcome.residual
        if result is None:  # inside: a failure leaves no progress line behind its error
            raise DataError(str(outcome.residual_error))
    _print(result, [(row_label(row, outcome.analysis.cycle), row) for row in outcome.loop_table])
    try:
        if args.json is not None:
            args.json.write_text(json.dumps(result.summary(), indent=1))
        if args.csv is not None:
            result.curves().to_csv(args.csv, index=False, float_format="%.6g")
    except OSError as error:
        raise DiskFullError(f"cannot write {error.filename}: {error.strerror or error}") from None
    if not args.quiet:
        print(f"added: {', '.join(e.candidate.name for e in result.added) or 'nothing'}", file=sys.stderr)
    return 0
