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


ONTO_AN_INPUT = {  # (arguments, the output named twice or the input it names): refused even with --force
    "fit-friction --json onto the run": (["fit-friction", "{run}", "--json", "{run}"], "{run}", "an input"),
    "fit-motoring --json onto the run": (["fit-motoring", "{run}", "--json", "{run}"], "{run}", "an input"),
    "residual --csv onto the run": (["residual", "{run}", "--csv", "{run}"], "{run}", "an input"),
    "fit-friction --json and --write-engine one file": (["fit-friction", "{run}", "--json", "{out}",
                                                         "--write-engine", "{out}"], "{out}", "another output"),
    "residual --json and --csv one file": (["residual", "{run}", "--json", "{out}", "--csv", "{out}"], "{out}",
                                           "another output"),
}


@pytest.mark.parametrize("case", ONTO_AN_INPUT)
def test_an_output_onto_the_run_or_another_output_is_refused_even_with_force(case: str, tmp_path: Path):
    """The command-line sweep: `fit-friction RUN --json RUN --force` replaced the recording with the fit."""
    args, named, what = ONTO_AN_INPUT[case]
    run, out = tmp_path / "run.mcap", tmp_path / "fit.out"
    run.write_bytes(b"a recording")
    argv = [a.format(run=run, out=out) for a in args]
    done = subprocess.run([sys.executable, "-m", "postproc.cli", *argv, "--force"], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert done.returncode == EXIT_BAD_INPUT, done.stderr
    assert done.stderr.strip().splitlines() == [f"postproc: error: {named.format(run=run, out=out)} is {what} of "
                                                "this command: give each output a file of its own"]
    assert run.read_bytes() == b"a recording" and not out.exists()


def test_the_lab_engine_converter_keeps_an_existing_engine_file_without_force(tmp_path: Path):
    """It wrote over one unsaid: now refused, and with --force past the check (to the missing lab file)."""
    out = tmp_path / "engine.toml"
    out.write_text("kept")
    argv = [sys.executable, "-m", "postproc.lab_engine", str(tmp_path / "engine.json"), "--out", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=60, cwd=REPO)
    assert done.returncode == EXIT_BAD_INPUT
    assert done.stderr.strip().splitlines() == [f"lab_engine: error: {out} exists: give --force to overwrite it"]
    forced = subprocess.run([*argv, "--force"], capture_output=True, text=True, timeout=60, cwd=REPO)
    assert forced.returncode == EXIT_BAD_INPUT and "engine.json: no such file" in forced.stderr
    assert out.read_text() == "kept"
