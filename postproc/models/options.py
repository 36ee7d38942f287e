"""``ModelOptions``: every choice the models make beyond the engine file, as one frozen value.

The command line builds it (postproc/model_options.py), ``analyse()`` passes it whole to
``run_model``, the intervals (which vary one field at a time with ``replace``) and the
residual loop's candidates (which re-run the model with the analysis's own options), and
a batch stores it in DIR/batch.json. A new option is a field here, its flag in
model_options.py and the model that reads it. Imports nothing heavy: the CLI builds it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from coldphase.errors import BadInputError
from postproc.choices import (EVO_LOSSES, EVO_REFERENCES, FRICTION_TEMPERATURES, HOT_MAPS, UA_HEAT_FLOWS,
                              WALL_CHOICES)


@dataclass(frozen=True)
class ModelOptions:
    """The defaults are the paper's form, but for eq. 10's wall temperature (the walls where the run
    knows them: they lead the coolant); ``None`` overrides take the engine file's value."""

    viscosity_exponent: float | None = None  # eq. 2's i
    ua_w_per_k: float | None = None  # eq. 10's UA
    evo_reference: str = "engine"  # hot EVO: the engine file's evo_hot_deg, or the hot phase's measured
    friction_temperature: str = "sump"  # eq. 2's oil temperature: the sump or the film estimate
    evo_loss: str = "linear"  # early EVO: the paper's 1 - d_evvt/180, or the polytropic work lost
    wall_temperature: str = "auto"  # eq. 10's: the coolant, a head thermocouple, the wall node, or the best read
    viscous_fraction: float | None = None  # share of hot friction that scales with viscosity (fit-motoring's)
    hot_map: str = "engine"  # the engine file's fuel map, or "data": fitted on the hot phase (models/data_map.py)
    ua_heat_flow: str = "cycle"  # eq. 10's UA at the cycle's heat flow (needs the engine file's ua_fuel_g_per_s)
    torque_friction_share: float | None = None  # share of the extra friction EMS_EngTorqueAct shows (None: measured)

    def __post_init__(self) -> None:
        if self.viscosity_exponent is not None and not 0 < self.viscosity_exponent < 1:
            raise BadInputError("--viscosity-exponent must be between 0 and 1 (the paper: 0.19-0.30)")
        if self.ua_w_per_k is not None and not 0 <= self.ua_w_per_k <= 10_000:  # NaN fails too; the engine file's range
            raise BadInputError("--ua must be between 0 and 10000 W/K")
        if self.viscous_fraction is not None and not 0 <= self.viscous_fraction <= 1:
            raise BadInputError("--viscous-fraction must be between 0 and 1 (a share of hot friction)")
        if self.torque_friction_share is not None and not 0 <= self.torque_friction_share <= 1:
            raise BadInputError("the torque's friction share must be between 0 and 1")
        for what, value, allowed in (("EVO reference", self.evo_reference, EVO_REFERENCES),
                                     ("friction temperature", self.friction_temperature, FRICTION_TEMPERATURES),
                                     ("EVO loss", self.evo_loss, EVO_LOSSES),
                                     ("wall temperature", self.wall_temperature, WALL_CHOICES),
                                     ("hot map", self.hot_map, HOT_MAPS),
                                     ("UA heat flow", self.ua_heat_flow, UA_HEAT_FLOWS)):
            if value not in allowed:
                raise BadInputError(f"{what} {value!r}: use {' or '.join(allowed)}")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)
