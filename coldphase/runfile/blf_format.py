"""Vector's binary logging format (CANalyzer, CANoe, python-can's BLFWriter).

Read with python-can's ``can.BLFReader``, frames only (coldphase/runfile/canlog.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from coldphase.runfile.base import Recovered, RunData
from coldphase.runfile.canlog import not_recoverable, read_log

KIND = "BLF"


def read(path: Path) -> RunData:
    import can  # python-can's io package loads only for a log

    return read_log(path, KIND, can.BLFReader, _cut)


def _cut(reader: Any, path: Path) -> str | None:
    """python-can's reader stops quietly at a cut container; the file header says how long the file was."""
    size = path.stat().st_size
    declared = int(getattr(reader, "file_size", 0) or 0)
    return f"{size} of the {declared} bytes its header declares" if 0 < size < declared else None


def recover(path: Path, out: Path | None) -> Recovered:
    return not_recoverable(path, KIND)
