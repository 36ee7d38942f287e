"""A short simulated run and its exports, made once per session by the real CLI (``daq simulate``, ``daq export``).

The run is the simulated US06 written straight to a file (600 s of driving: ~120,000 CAN frames of
6 messages, 60,000 samples of the 10 ms raster, 6,000 of the 100 ms one; ~2 s to make).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from tests.helpers.processes import daq


@pytest.fixture(scope="session")
def export_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("export")


@pytest.fixture(scope="session")
def us06_run(export_dir: Path) -> Path:
    path = export_dir / "us06.mcap"
    done = daq("simulate", "--cycle", "us06", "--out", str(path), "--quiet")
    assert done.returncode == 0, done.stderr
    return path


@pytest.fixture(scope="session")
def exported(us06_run: Path, export_dir: Path) -> Callable[..., Path]:
    """``exported(name, "--to", fmt, ...)``: the export of the US06 run into ``name``, made once per argument list."""
    made: dict[tuple[str, ...], Path] = {}

    def get(name: str, *args: str) -> Path:
        key = (name, *args)
        if key not in made:
            out = export_dir / name
            done = daq("export", str(us06_run), str(out), *args)
            assert done.returncode == 0, done.stderr
            assert f"wrote {out}" in done.stdout
            made[key] = out
        return made[key]

    return get


@pytest.fixture(scope="session")
def us06_data(us06_run: Path):
    """The run as the run-file reader gives it: what every export is checked against."""
    from coldphase.runfile import read_run

    return read_run(us06_run)
