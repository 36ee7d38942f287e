"""The full parse a first start leaves to a background process, and its check of the cut-out read.

``python -m daq.a2l_background A2L ENTRY SCANNED NAME...`` (started by ``daq/a2l_cache.py``)
builds the cache entry of the whole A2L with pya2ldb, then resolves the recorded names, the
events and the transports in both databases and writes what differs to the entry's
``scan-check.json`` (the next start warns about it in one line), then removes the cut-out's
temporary folder. It runs in its own session with its output in a log beside the cache, so
neither the recorder's terminal nor a Ctrl-C to the recorder reaches it; one lock file per
entry keeps two recorders from parsing the same file twice.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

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
        child = subprocess.Popen([sys.executable, "-m", "daq.a2l_background", str(path.resolve()), str(entry),
                                  str(scanned), *names], stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                                 start_new_session=True, cwd=Path(__file__).resolve().parents[1])
    lock.write_text(str(child.pid))
    return child.pid


def _running(lock: Path) -> bool:
    try:
        os.kill(int(lock.read_text()), 0)
    except (OSError, ValueError):
        return False
    return True


def check(path: Path, scanned: Path, names: list[str]) -> list[str]:
    """What the cut-out's database reads differently from the full one: names, "events", "transports"."""
    import sqlite3

    from daq.a2l import database_of, load_a2l

    full = load_a2l(path)
    db = sqlite3.connect(f"file:{scanned / 'entry' / 'a2l.a2ldb'}?mode=ro", uri=True)
    cut = database_of(path, db, json.loads((scanned / "entry" / "xcp.json").read_text()), None, partial=True)
    differ = [name for name in names if _read(cut, name) != _read(full, name)]
    differ += [what for what in ("events", "transports") if getattr(cut, what) != getattr(full, what)]
    return differ


def _read(a2l, name: str) -> str:
    """The scalars ``name`` stands for (their repr: a NaN default is not equal to itself), or the
    one-line error it is."""
    from coldphase.errors import BadInputError

    try:
        return repr(a2l.resolve(name))
    except BadInputError as error:
        return str(error)


def main(argv: list[str]) -> int:
    path, entry, scanned, names = Path(argv[0]), Path(argv[1]), Path(argv[2]), argv[3:]
    try:
        mismatches = check(path, scanned, names)
        from daq.a2l_cache import CHECK_NAME

        (entry / CHECK_NAME).write_text(json.dumps({"names": names, "mismatches": mismatches}))
        print(f"{path.name}: cached in {entry}; cut-out read checked: "
              f"{', '.join(mismatches) + ' differ' if mismatches else 'the same'}", flush=True)
        return 0
    finally:
        shutil.rmtree(scanned, ignore_errors=True)
        lock_path(entry).unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
