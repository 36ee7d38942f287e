"""Files coldphase ships inside the package, so that an installed wheel finds them.

In the repo they live where a user looks for them (``dbc/``, ``runs/sim-vehicle/``);
``coldphase/data/`` links to them and the wheel build copies what the links point at.
"""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
VEHICLE_DBC = DATA / "vehicle.dbc"  # the vehicle's CAN database (the contract's, every name kept)
ECU_A2L = DATA / "ecu.a2l"  # the simulated ECU's A2L
SIM_ENGINE = DATA / "sim-engine.toml"  # the simulated vehicle's engine characterization
SIM_VEHICLE = "coldphase simulated vehicle"  # how `daq simulate` names its car in a test sheet and a run file
SIM_SOURCE = "simulation"  # the recorder metadata's ``source`` of a run `daq simulate` wrote
