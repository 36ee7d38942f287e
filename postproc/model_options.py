"""The model's options, as every analysing command offers them (report, residual, batch).

One definition, so that `postproc residual` and `postproc batch` can be asked for exactly
the analysis `postproc report` made.
"""

from __future__ import annotations

import argparse
from typing import Any

from coldphase.errors import BadInputError
from postproc.choices import EVO_LOSSES, FRICTION_TEMPERATURES, WALL_TEMPERATURES


def add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--viscosity-exponent", type=float, metavar="I", help="override the engine file's i")
    p.add_argument("--ua", type=float, metavar="W_PER_K", help="override the engine file's UA")
    p.add_argument("--evo-reference", choices=("engine", "hot"), default="engine",
                   help="hot EVO: the engine file's evo_hot_deg, or the hot phase's measured ExhValveOpen")
    p.add_argument("--friction-temperature", choices=FRICTION_TEMPERATURES, default="sump",
                   help="oil temperature of eq. 2: the sump (the paper) or the engine file's film estimate")
    p.add_argument("--evo-loss", choices=EVO_LOSSES, default="linear",
                   help="early-EVO loss: the paper's 1 - d_evvt/180, or the polytropic expansion work lost")
    p.add_argument("--wall-temperature", choices=WALL_TEMPERATURES, default="coolant",
                   help="wall temperature of eq. 10: the coolant (the paper), a cylinder-head thermocouple on "
                        "TC_Ch2, or the engine file's wall node driven by coolant, oil and fuel ([heat.wall], "
                        "fitted by fit-friction); the walls lead the coolant while the engine warms")


def model_options(args: argparse.Namespace) -> dict[str, Any]:
    """``analyse()``'s keyword arguments from the parsed options, checked."""
    if args.viscosity_exponent is not None and not 0 < args.viscosity_exponent < 1:
        raise BadInputError("--viscosity-exponent must be between 0 and 1 (the paper: 0.19-0.30)")
    if args.ua is not None and args.ua < 0:
        raise BadInputError("--ua must not be negative")
    return {"viscosity_exponent": args.viscosity_exponent, "ua_w_per_k": args.ua,
            "evo_reference": args.evo_reference, "friction_temperature": args.friction_temperature,
            "evo_loss": args.evo_loss, "wall_temperature": args.wall_temperature}
