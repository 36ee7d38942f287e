"""``postproc report`` as its console script runs it: a report of an .mcap run imports python-can without its MF4
logger, so no asammdf, and writes the same bytes as a report in a process that has asammdf loaded; the cyclic
garbage collector the command pauses is running again for its caller."""

from __future__ import annotations

import gc
import subprocess
import sys
from pathlib import Path

from tests.helpers.paths import REPO

OUTPUTS = ("summary.json", "cold_phase.csv", "hot_phase.csv", "effects.csv", "phases.csv")


def test_a_report_of_an_mcap_run_imports_no_asammdf_and_writes_the_same_bytes(ftp_runs: dict[float, Path],
                                                                               tmp_path: Path):
    run = ftp_runs[25.0]
    light, heavy = tmp_path / "light", tmp_path / "heavy"
    script = ("import gc, sys; from postproc.cli import main; code = main(); "
              "print(sorted(m for m in ('asammdf', 'can', 'pandas') if sys.modules.get(m)), gc.isenabled()); "
              "sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", script, "report", str(run), "--out", str(light), "--quiet"],
                          capture_output=True, text=True, timeout=180, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['can', 'pandas'] True"

    import asammdf  # noqa: F401  # the heavy process: this one, with python-can's MF4 logger possible
    from postproc.cli import main

    assert gc.isenabled()
    assert main(["report", str(run), "--out", str(heavy), "--quiet"]) == 0
    assert gc.isenabled()
    for name in OUTPUTS:
        assert (light / name).read_bytes() == (heavy / name).read_bytes(), name
    assert (light / "report.html").stat().st_size > 300_000  # its figures inlined
