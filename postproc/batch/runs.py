"""Which files a batch analyses: glob patterns (``**`` included) to runs with a stable identity.

A run's key is a hash of its absolute path, so its result part keeps its name across
invocations; size and modification time tell a resumed batch whether the file changed.
"""

from __future__ import annotations

import glob
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from coldphase.errors import BadInputError
from coldphase.runfile import RUN_FILE_ENDINGS
from coldphase.runfile.folder import run_files


@dataclass(frozen=True)
class RunRef:
    path: Path  # absolute
    size: int  # a folder's: its run files' together
    mtime_ns: int  # a folder's: its newest run file's

    @property
    def key(self) -> str:
        return hashlib.sha1(str(self.path).encode()).hexdigest()[:12]

    @property
    def part_name(self) -> str:
        """The run's Parquet part in DIR/results/: readable, and unique per path."""
        return f"{self.path.stem}-{self.key}.parquet"

    def identity(self) -> dict[str, object]:
        return {"run": str(self.path), "run_name": self.path.name, "file_size": self.size,
                "file_mtime_ns": self.mtime_ns}


def find_runs(patterns: list[str]) -> list[RunRef]:
    """Every file the patterns match, once, sorted by path; a pattern ending in ``/`` matches folders, each
    one recording split over files (a CANedge session: coldphase/runfile/folder.py). No match at all is the
    user's to fix."""
    paths: set[Path] = set()
    for pattern in patterns:
        wanted = Path.is_dir if pattern.endswith(("/", os.sep)) else Path.is_file
        paths.update(Path(p).resolve() for p in glob.glob(pattern, recursive=True) if wanted(Path(p)))
    if not paths:
        raise BadInputError(f"no run file matches {' '.join(repr(p) for p in patterns)}")
    runs = []
    for path in sorted(paths):
        stats = [f.stat() for f in run_files(path, RUN_FILE_ENDINGS)] if path.is_dir() else [path.stat()]
        runs.append(RunRef(path, sum(s.st_size for s in stats), max((s.st_mtime_ns for s in stats), default=0)))
    return runs
