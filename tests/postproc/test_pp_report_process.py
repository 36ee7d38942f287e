"""``postproc report`` as its console script runs it: a report of an .mcap run imports python-can without its MF4
logger, so no asammdf, pandas without pyarrow (coldphase/lean_imports.py), and the report process itself no
matplotlib (its figures are drawn by two forked processes, postproc/figure_worker.py, which import neither
python-can nor cantools); it writes the same bytes as
a report in a process that has asammdf (and so pyarrow) loaded and draws its figures itself, and the same when its
drawers die; the cyclic garbage collector the command pauses is running again for its caller."""

from __future__ import annotations

import base64
import gc
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers.paths import REPO

OUTPUTS = ("summary.json", "cold_phase.csv", "hot_phase.csv", "effects.csv", "phases.csv")
DRAWERS = {"COLDPHASE_FIGURE_DRAWERS": "always"}  # forked even on a loaded machine (by default only where idle)
FIGURES = ("increase_over_time", "contributions_by_distance", "cold_vs_hot_inputs", "phases", "residual")


def _pngs(report: Path) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]*)"', report.read_text())]


@pytest.fixture(scope="module")
def light(ftp_runs: dict[float, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report of the console script's process, which prints what it imported."""
    out = tmp_path_factory.mktemp("light") / "report"
    drawers = out.parent / "drawers"
    drawers.mkdir()
    script = ("import gc, os, sys; from postproc import figure_worker; from postproc.cli import main\n"
              "HEAVY = ('asammdf', 'can', 'cantools', 'matplotlib', 'pandas', 'pyarrow')\n"
              "def loaded(): return sorted(m for m in HEAVY if sys.modules.get(m))\n"
              "serve = figure_worker._serve\n"
              "def served(inbox, outbox):  # each drawer, once its figures are sent: what it had to import\n"
              "    serve(inbox, outbox)\n"
              f"    open(os.path.join({str(drawers)!r}, str(os.getpid())), 'w').write(repr(loaded()))\n"
              "figure_worker._serve = served\n"
              "code = main(); print(loaded(), gc.isenabled()); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", script, "report", str(ftp_runs[25.0]), "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=180, cwd=REPO, env=os.environ | DRAWERS)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['can', 'cantools', 'pandas'] True"  # no asammdf, pyarrow or matplotlib
    assert done.stderr == ""  # --quiet: nor from its drawers
    # the drawers, forked before the report imports python-can and cantools, never need them
    assert [p.read_text() for p in drawers.iterdir()] == ["['matplotlib', 'pandas']"] * 2
    return out


def test_a_report_of_an_mcap_run_imports_no_asammdf_and_writes_the_same_bytes(ftp_runs: dict[float, Path],
                                                                               light: Path, tmp_path: Path,
                                                                               monkeypatch: pytest.MonkeyPatch):
    heavy = tmp_path / "heavy"
    monkeypatch.setenv("COLDPHASE_FIGURE_DRAWERS", "never")  # the figures drawn in this process: the same bytes
    import asammdf  # noqa: F401  # the heavy process: this one, with python-can's MF4 logger possible
    from postproc.cli import main

    assert gc.isenabled()
    assert main(["report", str(ftp_runs[25.0]), "--out", str(heavy), "--quiet"]) == 0
    assert gc.isenabled()
    for name in OUTPUTS:
        assert (light / name).read_bytes() == (heavy / name).read_bytes(), name
    assert (light / "report.html").stat().st_size > 300_000  # its figures inlined
    assert _pngs(light / "report.html") == _pngs(heavy / "report.html")


def test_drawers_that_die_leave_the_report_whole_with_the_same_figures(ftp_runs: dict[float, Path], light: Path,
                                                                      tmp_path: Path,
                                                                      monkeypatch: pytest.MonkeyPatch):
    from postproc import figure_worker
    from postproc.cli import main
    from postproc.report import plots

    def dies(inbox: object, outbox: object) -> None:  # each forked drawer, before it draws anything
        os._exit(9)

    drawn_here: list[str] = []
    draw = plots.draw

    def counted(name: str, o: object) -> bytes:
        drawn_here.append(name)
        return draw(name, o)  # type: ignore[arg-type]  # the Outcome, passed through

    monkeypatch.setenv("COLDPHASE_FIGURE_DRAWERS", "always")
    monkeypatch.setattr(figure_worker, "_serve", dies)
    monkeypatch.setattr(plots, "draw", counted)
    out = tmp_path / "fallback"
    assert main(["report", str(ftp_runs[25.0]), "--out", str(out), "--quiet"]) == 0
    assert sorted(drawn_here) == sorted(FIGURES)  # every figure drawn in this process
    for name in OUTPUTS:
        assert (light / name).read_bytes() == (out / name).read_bytes(), name
    assert _pngs(light / "report.html") == _pngs(out / "report.html")  # the drawers' PNGs, byte for byte


def test_drawers_are_forked_as_asked_and_not_at_all_when_told_not_to(monkeypatch: pytest.MonkeyPatch):
    from postproc import figure_worker

    for when, forked in (("never", False), ("always", True)):
        monkeypatch.setenv("COLDPHASE_FIGURE_DRAWERS", when)
        drawers = figure_worker.FigureDrawers()
        assert (len(drawers.pids), len(drawers.lanes)) == ((1, 2) if forked else (0, 0))
        drawers.stop()  # a report that ends before its Outcome: the drawer killed and reaped
        assert drawers.pids == [] and drawers.lanes == []
