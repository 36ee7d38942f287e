"""The simulated car's physics, one module per part, each stepped once per 10 Hz step by a procedure:
``driver`` (follows the trace), ``body`` (road load, brakes), ``powertrain`` (engine speed and torque
through the ``transmission``), ``engine`` (friction, efficiency), ``combustion`` (catalyst heating,
fuel by truth stage), ``thermal`` (metal, coolant, oils, the coolant sensor), ``effects`` (what the
paper's model lacks); ``car`` builds them from a ``SimConfig``."""
