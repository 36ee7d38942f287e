"""The wheel carries its data files, as files: the DBC, the A2L, the simulated engine and the cycles.

In the repo ``coldphase/data/`` holds symlinks to ``dbc/`` and ``runs/sim-vehicle/``; a wheel that
kept the links (or left the files out) would install a ``daq`` and ``postproc`` that find nothing.
"""

from __future__ import annotations

import shutil
import stat
import subprocess
import sys
import zipfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pytest

from coldphase.cycles import TRACES
from tests.helpers.paths import REPO

SHIPPED = {
    "coldphase/data/vehicle.dbc": REPO / "dbc" / "vehicle.dbc",
    "coldphase/data/ecu.a2l": REPO / "dbc" / "ecu.a2l",
    "coldphase/data/ecu.hex": REPO / "dbc" / "ecu.hex",
    "coldphase/data/sim-engine.toml": REPO / "runs" / "sim-vehicle" / "engine.toml",
    **{f"coldphase/cycles/{name}.csv": REPO / "coldphase" / "cycles" / f"{name}.csv" for name in TRACES},
}


def _isolation() -> list[str]:
    """Build with this environment's setuptools when it is new enough (no download), else isolated."""
    try:
        major = int(version("setuptools").split(".")[0])
    except PackageNotFoundError:  # not installed here: pip fetches it
        return []
    return ["--no-build-isolation"] if major >= 77 else []


def _source_tree(target: Path) -> Path:
    """What the build reads, links kept as links: building in a copy leaves no build/ in the checkout
    and no stale module from an earlier layout in the wheel."""
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, target / name)
    for name in ("coldphase", "daq", "postproc", "dbc", "runs/sim-vehicle"):
        shutil.copytree(REPO / name, target / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return target


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> zipfile.ZipFile:
    out = tmp_path_factory.mktemp("wheel")
    source = _source_tree(tmp_path_factory.mktemp("source"))
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", *_isolation(),
                           "--wheel-dir", str(out), str(source)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    (path,) = out.glob("coldphase-*.whl")
    return zipfile.ZipFile(path)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_the_wheel_holds_every_data_file_as_a_file(wheel: zipfile.ZipFile) -> None:
    entries = {info.filename: info for info in wheel.infolist()}
    missing = sorted(set(SHIPPED) - set(entries))
    assert not missing, missing
    for name, source in SHIPPED.items():
        assert not stat.S_ISLNK(entries[name].external_attr >> 16), f"{name} is a symlink in the wheel"
        assert wheel.read(name) == source.read_bytes(), f"{name} differs from {source.relative_to(REPO)}"


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_the_wheel_installs_the_packages_and_their_commands_only(wheel: zipfile.ZipFile) -> None:
    names = wheel.namelist()
    tops = {name.split("/")[0] for name in names if not name.split("/")[0].endswith(".dist-info")}
    assert tops == {"coldphase", "daq", "postproc"}
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    text = wheel.read(entry_points).decode()
    assert "daq = daq.cli:main" in text and "postproc = postproc.cli:main" in text
