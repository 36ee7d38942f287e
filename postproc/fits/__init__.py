"""Fits of the engine file's parameters from their own test runs, beside the FTP-75 analysis.

``fit_friction``: the viscosity exponent i and eq. 10's UA (and the wall node) from a dyno
warm-up; ``fit_motoring``: the viscous fraction of hot friction from motoring plateaus.
"""
