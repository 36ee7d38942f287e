"""``postproc fit-friction DYNO_RUN``: the viscosity exponent i and UA from a dyno warm-up (eqs. 4-7, 10).

The analysis loads in ``run()``: every ``postproc`` command imports this module to register
its options, and ``--help`` must not pay for numpy, pandas, scipy and matplotlib.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from coldphase.dbc_option import add_dbc_option
from coldphase.output_options import add_force, refuse_existing
from coldphase.errors import EXIT_DATA
from postproc import names

if TYPE_CHECKING:
    from postproc.fits.fit_friction import FrictionFit


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "fit-friction", help="fit the viscosity exponent i (and UA) from a dyno warm-up",
        description="Fit i of FMEP/FMEP_hot = (nu/nu_hot)^i jointly with eq. 10's UA on a warm-up at one "
                    "speed and torque (e.g. `daq simulate --cycle dyno`), with its uncertainty.")
    p.add_argument("run", type=Path, help="the dyno warm-up recording (.mcap or .mf4)")
    p.add_argument("--engine", type=Path, metavar="TOML",
                   help="engine characterization (default: the simulated vehicle's)")
    p.add_argument("--wall-temp", default="auto", metavar="CHANNEL",
                   help=f"the wall temperature of eq. 10: a channel name, or auto (default): the head "
                        f"thermocouple TC_Ch2 where it reads, else {names.COOLANT}")
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the fit as JSON")
    p.add_argument("--write-engine", type=Path, metavar="ENGINE.toml",
                   help="write the --engine file with every reading of the fit in it (i, its sigma, UA, the dyno's "
                        "fuel flow, the readings the warm-up does not rule out, the wall node), each commented")
    p.add_argument("--channels", type=Path, metavar="MAP.toml",
                   help="channel map: the file's channel names and units -> the contract's (docs/channels.md)")
    add_dbc_option(p)
    add_force(p, "--json FILE and --write-engine ENGINE.toml")
    p.add_argument("--quiet", action="store_true", help="no progress (the fit still prints)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from postproc.fits.fit_friction import fit_friction
    from postproc.output import write_json
    from coldphase import dbcs
    from postproc.pipeline import channels
    from postproc.pipeline.reading import Reading
    from postproc.progress import progress_bar

    refuse_existing([args.json, args.write_engine], args.force, inputs=[args.run, args.channels])
    reading = Reading(dbcs.checked(args.dbc), channels.map_at(args.channels))  # the file's names -> the contract's
    with progress_bar(not args.quiet) as report:
        fit = fit_friction(args.run, args.engine, args.wall_temp, progress=report, reading=reading)
    _print_fit(fit)
    _print_ridge(fit, paste=args.write_engine is None)
    for note in fit.notes:
        print(f"  note: {note}")
    if args.json is not None:
        write_json(args.json, fit.as_dict())
    if args.write_engine is not None:  # on a bound too: marked there, so the fit is kept, never taken as a result
        from postproc.fits.engine_update import write_engine
        write_engine(args.engine, fit.as_dict(), args.write_engine)
        if not args.quiet:
            print(f"wrote {args.write_engine}: i, its sigma, UA, the dyno's fuel flow, {len(fit.alternatives)} "
                  f"readings not ruled out{', the wall node' if fit.wall_node else ''}")
    if not fit.is_result:  # on a bound: the data cannot give the value
        where = f"; {args.write_engine} has it marked" if args.write_engine else ""
        print(f"postproc: error: {', '.join(sorted(fit.bounds))} on a physical bound: the fit is a diagnosis, "
              f"not values for the engine file{where}", file=sys.stderr)
        return EXIT_DATA
    return 0


def _print_fit(fit: FrictionFit) -> None:
    """The fit, its uncertainty and the diagnoses beside it."""
    print(f"{fit.source.name}: {fit.speed_rpm:.0f} rpm / {fit.torque_nm:.0f} Nm for {fit.duration_s:.0f} s, "
          f"oil {fit.oil_degc[0]:.0f} -> {fit.oil_degc[1]:.0f} degC, walls ({fit.wall_channel}) "
          f"{fit.wall_degc[0]:.0f} -> {fit.wall_degc[1]:.0f} degC")
    i_text = f"{fit.viscosity_exponent:.3f} +- {fit.sigma:.3f}"
    ua_text = f"{fit.ua_w_per_k:.0f} +- {fit.ua_sigma_w_per_k:.0f} W/K"
    if "viscosity_exponent" in fit.bounds:
        i_text = f"{fit.viscosity_exponent:.3f} AT ITS {fit.bounds['viscosity_exponent'].upper()} BOUND, not a result"
    if "ua_w_per_k" in fit.bounds:
        ua_text = f"{fit.ua_w_per_k:.0f} W/K AT ITS {fit.bounds['ua_w_per_k'].upper()} BOUND, not a result"
    print(f"  i  = {i_text}   (statistical +- {fit.sigma_statistical:.3f}; "
          f"early / late half {fit.half_exponents[0]:.3f} / {fit.half_exponents[1]:.3f})")
    print(f"  UA = {ua_text}   (hot map scaled by {fit.map_scale:.4f}; "
          f"rms residual {fit.rms_residual_g_s * 1000:.2f} mg/s)")
    print(f"  naive i with UA = 0: {fit.naive_exponent:.3f} (a diagnosis, not a result: counts the warming walls "
          "as friction)")
    if fit.wall_node is not None:
        w = fit.wall_node
        print(f"  wall node (eq. 10 --wall-temperature estimate): follows {fit.wall_channel} within "
              f"{fit.wall_node_rms_k:.2f} K rms; engine file, [heat.wall]: heat_k_per_kj = {w.heat_k_per_kj:.4g}, "
              f"to_coolant_per_s = {w.to_coolant_per_s:.4g}, to_oil_per_s = {w.to_oil_per_s:.4g}, "
              f"cold_draw_per_s = {w.cold_draw_per_s:.4g}, hot_wall_degc = {w.hot_wall_degc:.4g}")


def _print_ridge(fit: FrictionFit, *, paste: bool) -> None:
    """What the warm-up cannot tell apart (postproc/fits/dyno_ridge.py); with ``paste`` (no --write-engine)
    the engine file's lines for it."""
    if not fit.alternatives or fit.hot_fuel_g_s is None:
        return
    from postproc.fits.dyno_ridge import toml_lines
    alts = fit.alternatives
    print(f"  the warm-up cannot tell the film from the sump: over the readings it does not rule out, "
          f"i = {min(a.viscosity_exponent for a in alts):.3f}..{max(a.viscosity_exponent for a in alts):.3f}, "
          f"UA = {min(a.ua_w_per_k for a in alts):.0f}..{max(a.ua_w_per_k for a in alts):.0f} W/K, moving "
          "together (the +- above holds the film weight fixed); the report's intervals take each")
    if not paste:
        return
    print("  not ruled out by the warm-up (oil-film coolant weight w: i, UA); engine file lines:")
    for line in toml_lines(fit.alternatives, fit.hot_fuel_g_s):
        print(f"    {line}")
