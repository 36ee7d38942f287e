"""The lab workflow on the command line: `fit-friction --write-engine` puts every reading of the fit into the
engine file, and the README's three commands give the benchmark's shares (benchmarks/bench_external.py)."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from postproc.engine_file import DEFAULT_ENGINE, load_engine
from tests.helpers.paths import REPO, SHARED

EXTERNAL = Path(os.environ.get("COLDPHASE_EXTERNAL_DATA") or SHARED / "data" / "external")
WRITTEN = {("friction", "viscosity_exponent"), ("friction", "viscosity_exponent_sigma"), ("heat", "ua_w_per_k"),
           ("heat", "ua_fuel_g_per_s"), ("heat", "wall"), ("friction", "dyno_alternatives")}


def _postproc(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "postproc.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd)


def _six(value: float) -> float:
    return float(f"{value:.6g}")


def _without_written(data: dict) -> dict:
    return {table: {k: v for k, v in body.items() if (table, k) not in WRITTEN} if isinstance(body, dict) else body
            for table, body in data.items()}


def test_write_engine_puts_every_reading_of_the_fit_into_the_engine_file(dyno_plain: Path, tmp_path: Path):
    """The simulated dyno (head thermocouple: a wall node), then the same warm-up on the coolant alone (the ridge's
    readings): each value is the fit's --json to six digits, commented with where it came from; everything else of
    the file it fitted with is as it was."""
    engine, fit_json = tmp_path / "engine.toml", tmp_path / "fit.json"
    done = _postproc("fit-friction", dyno_plain, "--json", fit_json, "--write-engine", engine)
    assert done.returncode == 0, done.stderr
    assert f"wrote {engine}" in done.stdout and "engine file lines" not in done.stdout  # nothing left to paste
    fit, written = json.loads(fit_json.read_text()), load_engine(engine)
    assert written.friction.viscosity_exponent == _six(fit["viscosity_exponent"])
    assert written.friction.viscosity_exponent_sigma == _six(fit["viscosity_exponent_sigma"])
    assert (written.heat.ua_w_per_k, written.heat.ua_fuel_g_per_s) == (_six(fit["ua_w_per_k"]),
                                                                       _six(fit["hot_fuel_g_s"]))
    assert written.heat.wall is not None and written.heat.wall.to_coolant_per_s == \
        _six(fit["wall_node"]["to_coolant_per_s"])
    text = engine.read_text()
    for key in ("viscosity_exponent", "viscosity_exponent_sigma", "ua_w_per_k", "ua_fuel_g_per_s"):
        line = next(ln for ln in text.splitlines() if ln.startswith(f"{key} ="))
        assert f"# postproc fit-friction {dyno_plain.name}" in line and "PLACEHOLDER" not in line
    source = tomllib.loads(DEFAULT_ENGINE.read_text())
    assert _without_written(tomllib.loads(text)) == _without_written(source)

    coolant = tmp_path / "engine-coolant.toml"
    done = _postproc("fit-friction", dyno_plain, "--wall-temp", "EMS_CoolantTemp", "--engine", engine,
                     "--json", fit_json, "--force", "--write-engine", coolant, "--quiet")
    assert done.returncode == 0, done.stderr
    fit, ridge = json.loads(fit_json.read_text()), load_engine(coolant).friction.dyno_alternatives
    assert len(fit["alternatives"]) >= 1
    assert ridge == tuple((_six(a["film_coolant_weight"]), _six(a["viscosity_exponent"]), _six(a["ua_w_per_k"]))
                          for a in fit["alternatives"])
    assert load_engine(coolant).friction.viscosity_exponent == _six(fit["viscosity_exponent"])


def test_write_engine_refuses_an_existing_file_and_marks_a_fit_on_its_bound(tmp_path: Path):
    """An existing output is one line, exit 3, unchanged; a fit on its physical bound is written (the fit is kept)
    with the bound marked on its line, and is still exit 5 with one line."""
    run = tmp_path / "dyno_075.mcap"
    subprocess.run([sys.executable, "-m", "daq.cli", "simulate", "--cycle", "dyno", "--viscosity-exponent", "0.75",
                    "--out", str(run), "--quiet"], check=True, capture_output=True, timeout=120)
    engine = tmp_path / "engine.toml"
    engine.write_text("keep me\n")
    done = _postproc("fit-friction", run, "--write-engine", engine, "--quiet")
    assert done.returncode == 3 and done.stderr.count("\n") == 1 and "--force" in done.stderr
    assert engine.read_text() == "keep me\n"
    done = _postproc("fit-friction", run, "--write-engine", engine, "--quiet", "--force")
    assert done.returncode == 5 and done.stderr.count("\n") == 1 and "has it marked" in done.stderr
    line = next(ln for ln in engine.read_text().splitlines() if ln.startswith("viscosity_exponent ="))
    assert "AT ITS UPPER BOUND" in line and "not a result" in line
    assert load_engine(engine).friction.viscosity_exponent == 0.5


def _readme_commands() -> list[list[str]]:
    """The README's lab workflow: the three commands of its block, in order."""
    text = (REPO / "README.md").read_text()
    block = re.search(r"<!-- lab workflow -->\s*```sh\n(.*?)```", text, re.S)
    assert block, "README.md has no lab-workflow block"
    return [shlex.split(line.split("  #")[0]) for line in block.group(1).splitlines()
            if line.startswith(("python ", "postproc "))]


def _shares(summary: dict) -> dict[str, float]:
    out = {f"share {k}": v for k, v in summary["increase_pct"].items()}
    out |= {f"{k} {end}": v for k, (lo, hi) in summary["interval_pct"].items() for end, v in (("lo", lo), ("hi", hi))}
    out |= {f"joint {k}": j["share"] for k, j in (summary.get("joint_pct") or {}).items()}
    return out


def test_the_readme_lab_workflow_gives_the_benchmarks_shares(tmp_path: Path):
    """convert, fit, report as a user types them from the README, against benchmarks/bench_external.py's own
    engine file and report of the same run: every share and interval end to 0.001 pt."""
    if not (EXTERNAL / "engine.json").exists():
        pytest.skip(f"needs the external engine's data in {EXTERNAL} (the shared test inputs beside the clone)")
    commands = _readme_commands()
    assert [c[:2] for c in commands] == [["python", "-m"], ["postproc", "fit-friction"], ["postproc", "report"]]
    assert commands[0][2] == "postproc.lab_engine" and "--write-engine" in commands[1]
    user = tmp_path / "user"
    user.mkdir()
    (user / "docs").symlink_to(REPO / "docs")  # the README's paths are the repo's
    for command in commands:
        argv = [a.replace("$DATA", str(EXTERNAL)) for a in command]
        argv = [sys.executable, *argv[1:]] if argv[0] == "python" else [sys.executable, "-m", "postproc.cli", *argv[1:]]
        done = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=user)
        assert done.returncode == 0, (command, done.stderr)
    run = Path(commands[2][2].replace("$DATA", str(EXTERNAL)))
    out = Path(commands[2][commands[2].index("--out") + 1])

    sys.path.insert(0, str(REPO / "benchmarks"))
    import bench_external

    bench = tmp_path / "bench"
    bench.mkdir()
    setup = bench_external.make_engine(EXTERNAL, bench)
    done = _postproc(*bench_external.report_command(run, setup.engine, bench / run.stem, []))
    assert done.returncode == 0, done.stderr
    ours = _shares(json.loads((user / out / "summary.json").read_text()))
    theirs = _shares(json.loads((bench / run.stem / "summary.json").read_text()))
    assert ours.keys() == theirs.keys() and len(ours) >= 15
    assert {k: round(v - theirs[k], 3) for k, v in ours.items()} == {k: 0.0 for k in ours}
