"""Starts the full parse a first start leaves to a background process (``daq/a2l/full_parse.py``).

``python -m daq.a2l.full_parse A2L ENTRY SCANNED NAME...`` (started here for ``daq/a2l/cache.py``)
builds the cache entry of the whole A2L with pya2ldb, then resolves the recorded names, the
events and the transports in both databases and writes what differs to the entry's
``scan-check.json`` (the next start warns about it in one line), then removes the cut-out's
temporary folder. It runs in its own session with its output in a log beside the cache, so
neither the recorder's terminal nor a Ctrl-C to the recorder reaches it; one lock file per
entry keeps two recorders from parsing the same file twice.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

LOCK_SUFFIX = ".building"


def lock_path(entry: Path) -> Path:
    return entry.parent / f".{entry.name}{LOCK_SUFFIX}"


def start_full_parse(path: Path, entry: Path, scanned: Path, names: list[str]) -> int | None:
    """The background parse's pid; None when another one is building this entry already."""
    lock = lock_path(entry)
    entry.parent.mkdir(parents=True, exist_ok=True)
    if _running(lock):
        return None
    log = open(entry.parent / f".{entry.name}.log", "ab")
    with log:
        child = subprocess.Popen([sys.executable, "-m", "daq.a2l.full_parse", str(path.resolve()), str(entry),
                                  str(scanned), *names], stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                 cwd=Path(__file__).resolve().parents[2], **_own_session())
    lock.write_text(str(child.pid))
    return child.pid


def _own_session() -> dict[str, Any]:
    """Out of reach of the recorder's Ctrl-C: a session of its own, or on Windows a process group."""
    if sys.platform == "win32":
        return {"creationflags": subprocess.CREATE_NEW_PROCESS_GROUP}
    return {"start_new_session": True}


def _running(lock: Path) -> bool:
    try:
        pid = int(lock.read_text())
    except (OSError, ValueError):
        return False
    return _alive(pid)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs. Not by os.kill(pid, 0) on Windows: there it ends the process."""
    if sys.platform == "win32":
        import ctypes

        kernel32 = ctypes.windll.kernel32
        handle = kernel32.OpenProcess(0x1000, False, pid)  # PROCESS_QUERY_LIMITED_INFORMATION
        if not handle:
            return False
        code = ctypes.c_ulong()
        answered = kernel32.GetExitCodeProcess(handle, ctypes.byref(code))
        kernel32.CloseHandle(handle)
        return bool(answered) and code.value == 259  # STILL_ACTIVE
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return True
