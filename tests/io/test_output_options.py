"""--force on every command that writes a file: an existing output is refused in one line (exit 3) before any work,
and left as it was."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from coldphase.errors import EXIT_BAD_INPUT
from tests.helpers.paths import REPO

A2L = REPO / "dbc" / "ecu.a2l"
# (entry point, arguments with {out} the existing output and {run} a run that need not exist, the output's name)
CASES = {
    "postproc report": ("postproc.cli", ["report", "{run}", "--out", "{dir}"], "summary.json"),
    "postproc compare": ("postproc.cli", ["compare", "{run}", "{run}", "--out", "{dir}"], "compare.html"),
    "postproc residual --json": ("postproc.cli", ["residual", "{run}", "--json", "{out}"], "residual.json"),
    "postproc residual --csv": ("postproc.cli", ["residual", "{run}", "--csv", "{out}"], "residual.csv"),
    "postproc fit-friction --json": ("postproc.cli", ["fit-friction", "{run}", "--json", "{out}"], "fit.json"),
    "postproc fit-friction --write-engine": ("postproc.cli", ["fit-friction", "{run}", "--write-engine", "{out}"],
                                             "engine.toml"),
    "postproc fit-motoring --json": ("postproc.cli", ["fit-motoring", "{run}", "--json", "{out}"], "fit.json"),
    "daq recover --out": ("daq.cli", ["recover", "{run}", "--out", "{out}"], "rebuilt.mcap"),
    "daq calibrate --save": ("daq.cli", ["calibrate", "--a2l", str(A2L), "--xcp", "udp", "--save", "{out}"],
                             "params.toml"),
}


@pytest.mark.parametrize("case", CASES)
def test_an_existing_output_is_refused_without_force(case: str, tmp_path: Path):
    module, args, name = CASES[case]
    out = tmp_path / name
    out.write_text("kept")
    argv = [a.format(run=tmp_path / "run.mcap", dir=tmp_path, out=out) for a in args]
    done = subprocess.run([sys.executable, "-m", module, *argv], capture_output=True, text=True, timeout=120,
                          cwd=REPO)
    assert done.returncode == EXIT_BAD_INPUT, done.stderr
    assert done.stderr.strip().splitlines() == [f"{module.split('.')[0]}: error: {out} exists: give --force to "
                                                "overwrite it"]
    assert out.read_text() == "kept"


@pytest.mark.parametrize("case", ["postproc report", "daq recover --out"])
def test_with_force_the_command_goes_on(case: str, tmp_path: Path):
    """Past the check: the missing run is what it reports now."""
    module, args, name = CASES[case]
    (tmp_path / name).write_text("kept")
    argv = [a.format(run=tmp_path / "run.mcap", dir=tmp_path, out=tmp_path / name) for a in args]
    done = subprocess.run([sys.executable, "-m", module, *argv, "--force"], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert done.returncode == EXIT_BAD_INPUT and "exists" not in done.stderr and "run.mcap" in done.stderr
