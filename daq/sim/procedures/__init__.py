"""The tests the simulated car can run, each a short loop over the vehicle's steps writing 10 Hz rows:
``drive`` (a cycle on the chassis dyno, soaks included), ``dyno`` (the engine warming up at one
operating point) and ``motoring`` (the engine driven with the fuel cut at conditioned temperatures)."""
