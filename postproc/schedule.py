"""Which cycle a run drove: the one named on the command line, else its test sheet's ``[test] cycle``.

The definitions (trace and named phases) are ``coldphase.cycles``, shared with the simulator; a
cycle of the user's own comes as a CSV (``--cycle-file``). A sheet without a cycle is an FTP-75, as
every run was before there were others.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coldphase.cycles import FTP75, KMH_PER_MPS, Cycle, from_csv, named, shipped
from coldphase.errors import BadInputError

__all__ = ["KMH_PER_MPS", "Cycle", "chosen_cycle", "cycle_of_sheet"]


def chosen_cycle(name: str | None, cycle_file: str | Path | None) -> Cycle | None:
    """The cycle the command line names (``--cycle`` / ``--cycle-file``), or None to read it from the run."""
    if cycle_file is not None:
        return from_csv(cycle_file)
    return shipped(name) if name else None


def cycle_of_sheet(test: dict[str, Any], where: str) -> Cycle:
    """The cycle a run's test sheet names; a user's cycle needs its file (named in the sheet or given)."""
    sheet = test.get("test") or {}
    text = sheet.get("cycle")
    if not text:
        return shipped(FTP75)
    cycle = named(str(text))
    if cycle is not None:
        return cycle
    cycle_file = sheet.get("cycle_file")
    if cycle_file and Path(str(cycle_file)).is_file():
        return from_csv(str(cycle_file))
    raise BadInputError(f"{where}: the test sheet's cycle {text!r} is not a shipped one: give its trace with "
                        "--cycle-file CSV")
