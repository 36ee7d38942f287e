"""The commands on a Python without POSIX's extras, as a Windows lab PC has it (INCA's users' machines).

No Windows here, so tests/helpers/windows_like/sitecustomize.py takes away, in each child process, what a
Windows Python lacks (SIGHUP, poll, fork, set_blocking, SocketCAN, resource). Before, every `daq` command
stopped at its start with an AttributeError traceback (SIGHUP), and recording a udp_multicast bus or
simulating a car on one did too (poll, set_blocking). XCP over pyxcp is left out: pyxcp takes its own
Windows code paths by platform, which this Linux build does not have.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from coldphase.runfile import read_run
from tests.helpers.net import GROUP

WINDOWS_LIKE = Path(__file__).parent / "helpers" / "windows_like"


def _env(**extra: str) -> dict[str, str]:
    """The stand-in on the path; the report asked to fork its figure drawers whatever the load, so the missing
    fork is met every run (by default it forks only where a core is idle)."""
    return {**os.environ, "PYTHONPATH": f"{WINDOWS_LIKE}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
            "COLDPHASE_FIGURE_DRAWERS": "always", **extra}


def _run(*args: str, env: dict[str, str] | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=timeout,
                          env=env or _env())


def test_the_stand_in_takes_away_what_windows_lacks():
    done = _run("tests.helpers.windows_like_probe")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["SIGHUP:False", "poll:False", "fork:False", "set_blocking:False"]


def test_simulate_report_and_export_run_without_posix(tmp_path):
    for command in (("daq.cli", "--help"), ("postproc.cli", "--help")):
        assert _run(*command).returncode == 0
    run = tmp_path / "runs" / "sim.mcap"
    done = _run("daq.cli", "simulate", "--out", str(run), "--quiet")
    assert done.returncode == 0, done.stderr
    done = _run("postproc.cli", "report", str(run), "--out", str(tmp_path / "report"), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "report" / "report.html").stat().st_size > 0
    done = _run("daq.cli", "export", str(run), str(tmp_path / "sim.csv"), "--to", "csv", "--quiet")
    assert done.returncode == 0, done.stderr


def test_a_udp_multicast_bus_records_through_python_cans_recv_without_posix(tmp_path, free_udp_port):
    env = _env(CAN_CONFIG=f'{{"port": {free_udp_port()}}}')
    car = subprocess.Popen([sys.executable, "-m", "daq.cli", "simulate", "--interface", "udp_multicast",
                            "--channel", GROUP, "--speedup", "20"],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert car.stderr is not None
        said = car.stderr.readline()  # "simulated ftp75 ...": the drive is computed, its ~150 s of frames go out
        assert said.startswith("simulated"), said
        done = _run("daq.cli", "record", "--interface", "udp_multicast", "--channel", GROUP, "--out",
                    str(tmp_path / "bus.mcap"), "--duration", "6", "--quiet", env=env)
    finally:
        car.kill()
        car.wait()
    assert done.returncode == 0, done.stderr
    run = read_run(tmp_path / "bus.mcap")
    assert len(run.frames) > 1_000
    stamps = [e["detail"] for e in run.events if e["kind"] == "can_timestamps"]
    assert stamps and "interface receive times" in stamps[0]  # python-can's path, not the Linux socket drain
