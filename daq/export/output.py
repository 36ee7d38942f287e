"""Where an export writes: a temporary file renamed into place once complete, never over the run itself."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from coldphase.errors import DiskFullError
from daq.export.selection import usage_error

SUFFIXES = {"foxglove": (".mcap",), "csv": (".csv",), "parquet": (".parquet", ".pq"), "mf4": (".mf4",)}


def check_out(run: Path, out: Path, fmt: str, force: bool = False) -> None:
    """The format is known, the suffix says it, and the output is not a recorded run (or anything) to lose."""
    if fmt not in SUFFIXES:
        raise usage_error(f"--to {fmt!r}: unknown format; choose one of {', '.join(SUFFIXES)}")
    if out.suffix.lower() not in SUFFIXES[fmt]:
        raise usage_error(f"{out}: a {fmt} export is written to a {' or '.join(SUFFIXES[fmt])} file")
    if out.exists() and run.exists() and out.resolve() == run.resolve():
        raise usage_error(f"{out} is the run being exported: refusing to overwrite recorded data")
    if out.is_dir():
        raise usage_error(f"{out} is a directory")
    if out.exists() and not force:
        raise usage_error(f"{out} exists: give --force to replace it")


@contextlib.contextmanager
def replaced_atomically(out: Path) -> Iterator[Path]:
    """Yields a temporary path beside ``out``; renamed to ``out`` only when the block completes."""
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")  # asammdf keeps .mf4 last
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        os.replace(tmp, out)
    except OSError as error:
        raise DiskFullError(f"cannot write {out}: {error.strerror or error}") from error
    finally:
        tmp.unlink(missing_ok=True)
