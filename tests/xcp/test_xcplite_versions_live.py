"""``daq record`` and ``daq calibrate`` against XCPlite slaves other than the shared 917877c hello_xcp: V0.9.2,
V1.0.0, V6.4's C_Demo and 917877c built with other options (benchmarks/xcplite_versions.sh builds them into a
folder with a MANIFEST.tsv of name, commit, transport, port and change). Each runs in a folder of its own on its
own port; what comes back is checked against the slave's own behaviour: its counter steps by one per cycle and
wraps at params.counter_max, which a --set changes at once.

Builds nothing: it runs only where $COLDPHASE_XCPLITE_VERSIONS names that folder, else skips.
XCPlite 917877c sometimes exits at start with "XCP Server failed" (see test_xcplite_demos_live.py): a slave
that exits at once is started again.
"""

from __future__ import annotations

import csv
import fcntl
import os
import shutil
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from coldphase.runfile import read_run
from tests.helpers.processes import daq
from tests.helpers.xcplite import stop_slave
from tests.xcp.test_xcplite_version_a2ls import FIXTURES

ENV = "COLDPHASE_XCPLITE_VERSIONS"
BUILDS = Path(os.environ.get(ENV, "")) if os.environ.get(ENV) else None
STARTS = 50
A2L_WAIT_S = 30.0
# build -> (its counter, its event, arguments)
SLAVES = {"v092": ("loop_counter", "mainloop", []), "v100": ("counter", "mainloop", []),
          "v204_us": ("counter", "mainloop", []), "v204_mtu": ("counter", "mainloop", []),
          "v204_calabs": ("counter", "mainloop", []), "v204_refpage": ("counter", "mainloop", []),
          "v204_1page": ("counter", "mainloop", []), "v204_ctr": ("counter", "mainloop", []),
          "v64": ("wordCounter", "ecuTask", ["-port", "25618"])}
pytestmark = [pytest.mark.xdist_group("xcplite-versions"), pytest.mark.timeout(600),
              pytest.mark.skipif(BUILDS is None, reason=f"needs ${ENV}: a folder of XCPlite builds "
                                                         "(benchmarks/xcplite_versions.sh builds them)")]


def _manifest() -> dict[str, dict[str, str]]:
    with open(BUILDS / "MANIFEST.tsv") as table:  # type: ignore[operator]  # skipped without BUILDS
        return {row["name"]: row for row in csv.DictReader(table, delimiter="\t")}


def _a2l_in(folder: Path, pattern: str) -> Path | None:
    found = sorted(folder.glob(pattern))
    return found[0] if found else None


@contextmanager
def running(name: str, folder: Path) -> Iterator[list[str]]:
    """The build in ``folder``; yields the options that reach it, with the A2L it wrote itself: V0.9.2, V1.0.0 and
    V6.4 write theirs at start (named by their build time), 917877c on CONNECT or at exit, so it is started once
    and stopped first."""
    row = _manifest().get(name)
    binary = BUILDS / name / "hello_xcp" if BUILDS else Path()
    if row is None or not binary.is_file():
        pytest.skip(f"{name} is not built in {BUILDS}")
    _, _, args = SLAVES[name]
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(FIXTURES / "XCP_104.aml", folder)
    with open(f"/tmp/coldphase-xcplite-{row['port']}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if row["commit"].startswith("917877c"):
            stop_slave(_start(binary, folder, args))  # it writes its A2L at exit
        process = _start(binary, folder, args)
        try:
            deadline = time.monotonic() + A2L_WAIT_S
            while (a2l := _a2l_in(folder, "*.a2l")) is None and time.monotonic() < deadline:
                time.sleep(0.1)
            assert a2l is not None, f"{name} wrote no A2L: {(folder / 'slave.log').read_text()[-300:]}"
            yield ["--a2l", str(a2l), "--xcp", row["transport"], "--xcp-host", "127.0.0.1", "--xcp-port", row["port"]]
        finally:
            stop_slave(process)


def _start(binary: Path, folder: Path, args: list[str]) -> subprocess.Popen:
    for _ in range(STARTS):
        process = subprocess.Popen([str(binary), *args], cwd=folder, stdout=(folder / "slave.log").open("a"),
                                   stderr=subprocess.STDOUT)
        try:
            process.wait(3.0)
        except subprocess.TimeoutExpired:
            return process
    pytest.fail(f"{binary} exited at start {STARTS} times: {(folder / 'slave.log').read_text()[-300:]}")


def _counter(xcp: list[str], out: Path, counter: str, event: str) -> tuple[np.ndarray, np.ndarray, str]:
    done = daq("record", *xcp, "--measure", counter, "--out", str(out), "--duration", "3", timeout=300)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    batch = read_run(out).signals[event]
    return batch.values[:, 0].astype(np.int64), np.asarray(batch.timestamp_ns, np.int64), done.stderr


@pytest.mark.parametrize("name", sorted(set(SLAVES) - {"v64", "v204_calabs", "v204_refpage"}))
def test_every_sample_and_the_wrap_follows_a_set_counter_max(tmp_path: Path, name: str) -> None:
    counter, event, _ = SLAVES[name]
    with running(name, tmp_path / "ecu") as xcp:
        values, stamps, _ = _counter(xcp, tmp_path / "a.mcap", counter, event)
        assert len(values) > 1000 and set(np.diff(values) % 1025) == {1}  # counter_max 1024, inclusive
        assert np.all(np.diff(stamps) > 0)
        assert 0.8e6 < np.median(np.diff(stamps)) < 3e6  # the 1 ms loop (delay_us 1000) plus its own work
        changed = daq("calibrate", *xcp, "--set", "params.counter_max=300", "--get", "params.counter_max")
        assert changed.returncode == 0 and changed.stdout.strip() == "params.counter_max = 300", changed.stderr
        values, _, _ = _counter(xcp, tmp_path / "b.mcap", counter, event)
        assert values.max() == 300 and set(np.diff(values) % 301) == {1}


def test_started_on_the_reference_page_a_write_is_refused_until_page_working(tmp_path: Path) -> None:
    with running("v204_refpage", tmp_path / "ecu") as xcp:
        refused = daq("calibrate", *xcp, "--set", "params.counter_max=300")
        assert refused.returncode == 3 and "reference page 1" in refused.stderr, refused.stderr
        done = daq("calibrate", *xcp, "--page", "working", "--set", "params.counter_max=300")
        assert done.returncode == 0, done.stderr
        values, _, _ = _counter(xcp, tmp_path / "a.mcap", "counter", "mainloop")
        assert values.max() == 300 and set(np.diff(values) % 301) == {1}


def test_absolute_segments_are_read_and_a_write_that_kills_the_slave_is_one_line(tmp_path: Path) -> None:
    """917877c with OPTION_CAL_SEGMENTS_ABS reads right but dies (SIGSEGV) on any write to a parameter."""
    with running("v204_calabs", tmp_path / "ecu") as xcp:
        values, _, _ = _counter(xcp, tmp_path / "a.mcap", "counter", "mainloop")
        assert set(np.diff(values) % 1025) == {1}
        got = daq("calibrate", *xcp, "--get", "params.counter_max,params.delay_us")
        assert got.stdout.splitlines() == ["params.counter_max = 1024", "params.delay_us = 1000 us"], got.stderr
        written = daq("calibrate", *xcp, "--set", "params.counter_max=300")
        assert written.returncode == 4 and len(written.stderr.strip().splitlines()) == 2, written.stderr
        assert "Traceback" not in written.stderr and "SHORT_DOWNLOAD" in written.stderr


def test_v64_c_demo_every_sample_on_its_2_ms_event(tmp_path: Path) -> None:
    """A fixed 2 ms cycle: ECU-time gaps of a loaded machine's late cycles are said never sent, not lost."""
    with running("v64", tmp_path / "ecu") as xcp:
        values, _, said = _counter(xcp, tmp_path / "a.mcap", "wordCounter", "ecuTask")
        assert len(values) > 500 and set(np.diff(values) % 65536) == {1}
        line = next(line for line in said.splitlines() if line.startswith("XCP UDP"))
        assert " 0 lost" in line or "(all never sent: the packet counter shows every DTO came)" in line, said
        # its CONNECT answer offers no CAL/PAG: read by UPLOAD (its ecu.c's ecuPar), a write refused in one line
        got = daq("calibrate", *xcp, "--get", "ecuPar.cycleTimeUs,ecuPar.ampl")
        assert got.returncode == 0 and got.stdout.splitlines() == ["ecuPar.cycleTimeUs = 2000 us",
                                                                   "ecuPar.ampl = 400 V"], got.stderr
        written = daq("calibrate", *xcp, "--set", "ecuPar.ampl=100")
        assert written.returncode == 4 and "no calibration (CAL/PAG) resource" in written.stderr, written.stderr
