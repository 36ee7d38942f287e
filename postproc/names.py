"""The contract's signal names the analysis reads (docs/contract.md), in one place.

Recordings made elsewhere (INCA, CANape) use the same names, so these are the only
spelling the pipeline knows; derived columns are named with their units.
"""

ENGINE_SPEED = "EMS_EngSpeed"            # rpm
ENGINE_TORQUE = "EMS_EngTorqueAct"       # Nm, effective (brake) torque
ENGINE_RUNNING = "EMS_EngRunning"
FUEL_CUTOFF = "EMS_FuelCutoff"
FUEL_COUNTER = "EMS_FuelConsCounter"     # uL since key-on, wraps at 2^16
VEHICLE_SPEED = "ESP_VehicleSpeed"       # km/h
COOLANT = "EMS_CoolantTemp"              # degC
OIL = "TC_Ch1_OilSump"                   # degC, thermocouple in the sump
HEAD = "TC_Ch2"                          # degC, spare thermocouple: on the cylinder head where the lab fits one
SPARK_ACT = "IgnAngleAct"                # deg BTDC
SPARK_MBT = "IgnAngleMbt"                # deg BTDC
EVO = "ExhValveOpen"                     # deg from BDC
INJ_FUEL = "InjFuelMassFlow"             # g/s, the ECU's injector estimate
GEAR = "TCU_GearActual"
TCC_STATE = "TCU_TccState"               # vehicle.dbc: 0 open, 1 slipping, 2 locked, 3 invalid
TCC_LOCKED = 2

# Derived columns of the aligned time series.
FUEL_COUNTER_UL = "fuel_counter_ul"      # the counter unwrapped: uL since the start of the recording
SPARK_RETARD = "spark_retard_deg"        # IgnAngleMbt - IgnAngleAct

REQUIRED_FOR_MODEL = (ENGINE_SPEED, ENGINE_TORQUE, VEHICLE_SPEED, COOLANT, OIL, SPARK_ACT, SPARK_MBT, EVO)
