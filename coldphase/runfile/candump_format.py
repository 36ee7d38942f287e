"""Linux can-utils' ``candump -l`` log (SocketCAN).

Read with python-can's ``can.CanutilsLogReader``, frames only (coldphase/runfile/canlog.py).
"""

from __future__ import annotations

from pathlib import Path

from coldphase.runfile.base import Recovered, RunData
from coldphase.runfile.canlog import not_recoverable, read_log

KIND = "candump"


def read(path: Path) -> RunData:
    import can  # python-can's io package loads only for a log

    return read_log(path, KIND, can.CanutilsLogReader)


def recover(path: Path, out: Path | None) -> Recovered:
    return not_recoverable(path, KIND)
