"""``daq record`` and ``daq calibrate`` against Vector's XCPlite demos (commit 917877c) as running slaves, as a
user would: each demo in a folder of its own (it writes its A2L there on CONNECT), on its own port 5555.

Builds nothing: it runs only where $COLDPHASE_XCPLITE_DEMOS names a folder of built demos
(``bash benchmarks/xcplite_demos.sh XCPLITE_CHECKOUT`` builds them and runs this module), else skips. The
A2Ls come from tests/fixtures/xcplite_demos (the same demos wrote them; addresses are relative, so the same
on every start). What comes back is checked against each demo's own source: initial values, the counters.

XCPlite 917877c checks its server threads once right after start-up and exits with "XCP Server failed" when
its transmit thread is not running yet (a race on a loaded machine): a demo that exits at once is started
again (at most 50 times), which is the demo's behaviour, not the recorder's.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from coldphase.runfile import read_run
from tests.helpers.paths import REPO
from tests.helpers.processes import daq
from tests.helpers.xcplite import stop_slave

ENV = "COLDPHASE_XCPLITE_DEMOS"
DEMOS = Path(os.environ.get(ENV, "")) if os.environ.get(ENV) else None
FIXTURES = REPO / "tests" / "fixtures" / "xcplite_demos"
STARTS = 50  # a demo that exits at once (see above) is started again this often; each try costs ~0.1 s
PORT = 5555  # every demo of 917877c listens on 5555 (struct_demo on TCP, the others on UDP)
TRANSPORT = {"c_demo": "udp", "struct_demo": "tcp", "cpp_demo": "udp", "hello_xcp_cpp": "udp",
             "multi_thread_demo": "udp"}
pytestmark = [pytest.mark.xdist_group("xcplite-demos"), pytest.mark.timeout(600),
              pytest.mark.skipif(DEMOS is None, reason=f"needs ${ENV}: a folder of built XCPlite demos "
                                                         "(benchmarks/xcplite_demos.sh builds them)")]


def _alive_after(process: subprocess.Popen, seconds: float) -> bool:
    try:
        process.wait(seconds)
    except subprocess.TimeoutExpired:
        return True
    return False


@contextmanager
def running(demo: str, folder: Path) -> Iterator[list[str]]:
    """The demo in ``folder`` with its A2L beside it; yields the options that reach it."""
    binary = DEMOS / demo if DEMOS else Path()
    if not binary.is_file():
        pytest.skip(f"{binary} is not built")
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(FIXTURES / "XCP_104.aml", folder)
    a2l = shutil.copy(FIXTURES / f"{demo}.a2l", folder / f"{demo}.a2l")
    with open(f"/tmp/coldphase-xcplite-{PORT}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        for _ in range(STARTS):
            process = subprocess.Popen([str(binary)], cwd=folder, stdout=(folder / "slave.log").open("a"),
                                       stderr=subprocess.STDOUT)
            if _alive_after(process, 3.0):
                break
        else:
            pytest.fail(f"{demo} exited at start {STARTS} times: {(folder / 'slave.log').read_text()[-300:]}")
        try:
            yield ["--a2l", str(a2l), "--xcp", TRANSPORT[demo], "--xcp-host", "127.0.0.1", "--xcp-port", str(PORT)]
        finally:
            stop_slave(process)


def _record(xcp: list[str], out: Path, measure: str, seconds: int = 3):
    done = daq("record", *xcp, "--measure", measure, "--out", str(out), "--duration", str(seconds), timeout=300)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    return read_run(out), done.stderr


def test_c_demo_arrays_counters_and_calibration(tmp_path: Path) -> None:
    with running("c_demo", tmp_path / "ecu") as xcp:
        run, _ = _record(xcp, tmp_path / "c.mcap", "counter,g_counter16,array_f32,matrix_f32,params_copy.counter_max")
        batch = run.signals["mainloop"]
        column = {name: batch.values[:, i] for i, name in enumerate(batch.names)}
        counter = column["counter"].astype(np.int64)
        assert len(counter) > 500 and set(np.diff(counter) % 1025) == {1}  # every sample, wraps at 1024
        # the event comes before the globals are updated: g_counter16 is the previous cycle's counter
        assert set((counter - column["g_counter16"].astype(np.int64)) % 1025) == {1}
        assert set(column["params_copy.counter_max"]) == {1024}
        last = {name: value[-1] for name, value in column.items()}
        wraps = last["array_f32[1]"] - 100  # each element grows by its index per wrap of counter
        assert [last[f"array_f32[{i}]"] for i in range(8)] == [100 * i + wraps * i for i in range(8)]
        assert last["matrix_f32[1][1]"] == 200 + 2 * wraps and last["matrix_f32[3][7]"] == 1000 + 10 * wraps
        got = daq("calibrate", *xcp, "--get", "params.curve,params.map,g_param64,app_memory.test_dword")
        assert got.returncode == 0, got.stderr
        assert got.stdout.splitlines()[0] == "params.curve = [0, 1, 2, 3, 4, 3, 2, 1] Volt"
        assert got.stdout.splitlines()[2:] == ["g_param64 = 64", "app_memory.test_dword = 4"]
        changed = daq("calibrate", *xcp, "--set", "params.counter_max=300", "--get", "params.counter_max")
        assert changed.returncode == 0 and changed.stdout.strip() == "params.counter_max = 300", changed.stderr
        run, _ = _record(xcp, tmp_path / "c2.mcap", "counter,params_copy.counter_max", 2)
        after = run.signals["mainloop"]
        assert after.values[:, 0].max() <= 300 and set(after.values[:, 1]) == {300}
        image = tmp_path / "c.hex"
        saved = daq("calibrate", *xcp, "--upload-image", str(image))
        assert saved.returncode == 0, saved.stderr
        offline = daq("calibrate", "--a2l", xcp[1], "--image", str(image), "--get", "params.counter_max")
        assert offline.stdout.strip() == "params.counter_max = 300", offline.stderr


def test_struct_demo_structures_on_two_events_over_tcp(tmp_path: Path) -> None:
    with running("struct_demo", tmp_path / "ecu") as xcp:
        run, said = _record(xcp, tmp_path / "s.mcap", "counter,static_counter,heap_struct1.word_field,"
                                                      "static_struct1_array[2].struct_field.word_field")
        event, event2 = run.signals["event"], run.signals["event2"]
        counter = event.values[:, 0].astype(np.int64)
        assert np.array_equal(counter, event.values[:, 1].astype(np.int64))  # static_counter counts alike
        if "DTO packets lost" not in said:  # a loaded machine may overflow the demo's 32 KiB queue: then said
            assert set(np.diff(counter) % 65536) == {1}
            assert set(np.diff(event2.values[:, 0].astype(np.int64)) % 65536) == {1}  # heap_struct1.word_field
        # static_struct1_array[counter % 8].struct_field.word_field = counter: element 2 holds the last
        # counter that was 2 mod 8
        element = event.values[:, 2].astype(np.int64)
        assert set(element[counter > 16] % 8) == {2}


def test_cpp_demo_parameters_in_three_segments_and_five_base_pointers(tmp_path: Path) -> None:
    with running("cpp_demo", tmp_path / "cpp") as xcp:
        got = daq("calibrate", *xcp, "--get", "kParameters.counter_max,SigGen2.ampl,SigGen1.lookup.values")
        assert got.returncode == 0, got.stderr
        assert got.stdout.splitlines() == ["kParameters.counter_max = 1000", "SigGen2.ampl = 80 Volt",
                                           "SigGen1.lookup.values = [0, 0.5, 1, 0.5, 0, -0.5, -1, -0.5, 0, 0, 0]"]
        run, _ = _record(xcp, tmp_path / "cpp.mcap", "counter,temperature,SigGen1.value_")
        assert set(np.diff(run.signals["mainloop"].values[:, 0].astype(np.int64)) % 1001) == {1}


def test_hello_xcp_cpp_map_of_x_4_by_y_8(tmp_path: Path) -> None:
    with running("hello_xcp_cpp", tmp_path / "hello") as xcp:
        got = daq("calibrate", *xcp, "--get", "params.map,params.curve")
        assert got.returncode == 0, got.stderr
        cpp_map = [list(range(8)), list(range(11, 19)), list(range(21, 29)), list(range(31, 39))]
        assert got.stdout.splitlines()[0] == f"params.map = {np.array(cpp_map).T.tolist()}"


def test_multi_thread_demo_eight_events_and_a_threads_array(tmp_path: Path) -> None:
    """Eight threads, each its own event and its stack variables on it (task_3.array: 256 doubles)."""
    with running("multi_thread_demo", tmp_path / "ecu") as xcp:
        names = ",".join(f"task_{i}.counter,task_{i}.channel1" for i in range(1, 9))
        run, said = _record(xcp, tmp_path / "m.mcap", names + ",task_3.array")
        assert sorted(run.signals) == [f"task_{i}" for i in range(1, 9)]
        for i in range(1, 9):
            batch = run.signals[f"task_{i}"]
            counter = batch.values[:, batch.names.index(f"task_{i}.counter")].astype(np.int64)
            assert len(counter) > 100
            if "DTO packets lost" not in said:
                assert set(np.diff(counter) % 1025) == {1}  # params.counter_max 1024, inclusive
        assert len(run.signals["task_3"].names) == 2 + 256
        got = daq("calibrate", *xcp, "--set", "params.filter=0.5", "--get", "params.filter,params.period")
        assert got.returncode == 0 and got.stdout.splitlines() == ["params.filter = 0.5", "params.period = 3 s"]
