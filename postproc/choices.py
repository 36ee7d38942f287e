"""The model's named choices, in a module that imports nothing heavy.

Every ``postproc`` command registers its options from these when the CLI starts, so
``postproc --help`` must not pay for numpy, pandas or scipy to learn them.
"""

from __future__ import annotations

FRICTION_TEMPERATURES = ("sump", "film")  # which oil temperature eq. 2 takes (engine_file.film_degc)
WALL_TEMPERATURES = ("coolant", "head", "estimate")  # eq. 10's: the paper's, a head thermocouple, the wall node
# "auto": the first of these the run has: the walls measured, the walls estimated, the paper's coolant
WALL_PREFERENCE = ("head", "estimate", "coolant")
WALL_CHOICES = ("auto", *WALL_TEMPERATURES)
EVO_LOSSES = ("linear", "polytropic")  # early EVO: the paper's 1 - d_evvt/180, or the polytropic work lost
HOT_MAPS = ("engine", "data")  # the hot fuel map: the engine file's [fuel_map], or fitted on the hot phase's running
# eq. 10's UA: moved to the cycle's heat flow by Woschni's h ~ (p w)^0.8, in proportion to the fuel, or as fitted
UA_HEAT_FLOWS = ("cycle", "fuel", "dyno")
EVO_REFERENCES = ("engine", "hot")  # the hot EVO: the engine file's evo_hot_deg, or the hot phase's measured
