"""``postproc fit-motoring RUN``: the viscous fraction of hot friction from motoring tests at two oil temperatures.

The analysis loads in ``run()``: every ``postproc`` command imports this module to register
its options, and ``--help`` must not pay for numpy, pandas, scipy and matplotlib.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coldphase.dbc_option import add_dbc_option
from coldphase.output_options import add_force, refuse_existing
from coldphase.errors import EXIT_DATA
from postproc.choices import FRICTION_TEMPERATURES


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "fit-motoring", help="fit the viscous fraction of hot friction from motoring tests at two oil temperatures",
        description="Fit x of FMEP/FMEP_hot = 1 - x + x (nu/nu_hot)^i from the motored (fuel cut) friction at the "
                    "same speeds with the oil held cold and hot (e.g. `daq simulate --cycle motoring`), with i "
                    "from the engine file; x is bounded to 0..1.")
    p.add_argument("run", type=Path, help="the motoring recording (.mcap or .mf4)")
    p.add_argument("--engine", type=Path, metavar="TOML",
                   help="engine characterization: i, its sigma, the oil's viscosity (default: the simulated vehicle's)")
    p.add_argument("--friction-temperature", choices=FRICTION_TEMPERATURES, default="sump",
                   help="the oil temperature eq. 2 takes: the sump (default) or the engine file's film estimate; "
                        "fit with the choice the report will use")
    p.add_argument("--channels", type=Path, metavar="MAP.toml",
                   help="channel map: the file's channel names and units -> the contract's (docs/channels.md)")
    add_dbc_option(p)
    p.add_argument("--json", type=Path, metavar="FILE", help="also write the fit as JSON")
    add_force(p, "--json FILE")
    p.add_argument("--quiet", action="store_true", help="no progress (the fit still prints)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from postproc.fits.fit_motoring import fit_motoring
    from postproc.output import write_json
    from coldphase import dbcs
    from postproc.pipeline import channels
    from postproc.pipeline.reading import Reading
    from postproc.progress import progress_bar

    refuse_existing([args.json], args.force, inputs=[args.run, args.channels, args.engine])
    reading = Reading(dbcs.checked(args.dbc), channels.map_at(args.channels))  # the file's names -> the contract's
    with progress_bar(not args.quiet) as report:
        fit = fit_motoring(args.run, args.engine, args.friction_temperature, progress=report, reading=reading)
    pairs = fit.pairs
    print(f"{fit.source.name}: {len(fit.plateaus)} motoring plateaus, {len(pairs)} speeds at both oil settings "
          f"({fit.friction_temperature} temperature), i = {fit.viscosity_exponent:.3f} from the engine file")
    print("      speed    oil cold / hot    FMEP cold / hot   ratio   fully viscous      x")
    for p in pairs:
        print(f"  {p.hot.speed_rpm:5.0f} rpm  {p.t_cold_degc:5.1f} / {p.t_hot_degc:5.1f} C  {p.cold.fmep_bar:5.3f} / "
              f"{p.hot.fmep_bar:5.3f} bar  {p.ratio:5.3f}  {p.viscosity_ratio:14.3f}  {p.viscous_fraction:5.3f}")
    spread = f"spread over speeds +- {fit.sigma_spread:.3f}; from i +- {fit.sigma_exponent:.3f}"
    if fit.bound is None:
        print(f"  viscous_fraction = {fit.viscous_fraction:.3f} +- {fit.sigma:.3f}   ({spread})")
    else:
        print(f"  viscous_fraction = {fit.viscous_fraction:g} AT ITS {fit.bound.upper()} BOUND (the data ask for "
              f"{fit.unbounded:.3f} +- {fit.sigma:.3f}; {spread})")
    for note in fit.notes:
        print(f"  note: {note}")
    if args.json is not None:
        write_json(args.json, fit.as_dict())
    if not fit.is_result:
        print(f"postproc: error: viscous_fraction beyond its {fit.bound} bound by more than twice its uncertainty: "
              "the fit is a diagnosis, not a value for the engine file", file=sys.stderr)
        return EXIT_DATA
    print(f"  engine file, [friction] table:  {fit.engine_file_line()}")
    return 0
