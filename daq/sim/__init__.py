"""The simulated test vehicle: ``simulator.simulate(SimConfig)`` runs a test ``procedures`` step
the car's ``vehicle`` physics through, ``truth`` keeps the known answer, ``ecu`` publishes what the
car's electronics show, ``output`` writes it all as a recorded run would be."""
