"""Where the repo's shipped files are, for tests that name them on a command line."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DBC = REPO / "dbc" / "vehicle.dbc"
A2L = REPO / "dbc" / "ecu.a2l"
