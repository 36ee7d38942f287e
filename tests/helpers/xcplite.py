"""Vector's open-source XCPlite ``hello_xcp`` slave (../shared/xcp-slaves) as a real subprocess: an
ECU this project did not write, with the A2L it writes itself and the standard XCP_104.aml.

Each slave listens on a fixed port (UDP 25555, TCP 25558), so a slave's life holds a file lock
on its port: two test processes (or two xdist workers) that start the same slave wait for each
other instead of failing on "address in use". Tests that use it also carry
``pytest.mark.xdist_group("xcplite")`` so one worker runs them in turn.
"""

from __future__ import annotations

import fcntl
import shutil
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.helpers.paths import SHARED

SLAVES = SHARED / "xcp-slaves"
PORTS = {"udp": 25555, "tcp": 25558}
BINARIES = {"udp": "hello_xcp_udp_25555", "tcp": "hello_xcp_tcp_25558"}
A2L_NAMES = {"udp": "hello_xcp_200.a2l", "tcp": "hello_xcp_tcp_200.a2l"}
START_TIMEOUT_S = 30.0  # a loaded 2-core CI machine; the slave itself starts in milliseconds


@dataclass
class Slave:
    transport: str  # "udp" or "tcp"
    port: int
    folder: Path  # its working folder: its A2L and XCP_104.aml beside it
    process: subprocess.Popen  # the running one: replaced by restart()

    @property
    def a2l(self) -> Path:
        return self.folder / A2L_NAMES[self.transport]

    @property
    def xcp_args(self) -> list[str]:
        """What `daq record` and `daq calibrate` need to reach it."""
        return ["--a2l", str(self.a2l), "--xcp", self.transport, "--xcp-host", "127.0.0.1",
                "--xcp-port", str(self.port)]

    def kill(self) -> None:
        """SIGKILL: the ECU's power cut, nothing announced to the master."""
        self.process.kill()
        self.process.wait(10)

    def restart(self) -> None:
        """Power back: a new process in the same folder (its calibration .bin kept), on the same port,
        once it listens. The port lock stays with the ``running_slave`` that started the first."""
        self.process = _spawn(self.transport, self.folder)
        _wait_until_ready(self)


def require_slaves() -> Path:
    """The shared slaves' folder, or a skip that says why (users have no ../shared)."""
    if not (SLAVES / BINARIES["udp"]).is_file():
        pytest.skip(f"needs Vector's XCPlite slaves in {SLAVES} (the shared test inputs beside the clone, "
                    "or $COLDPHASE_SHARED)")
    return SLAVES


def _listening(transport: str, port: int) -> bool:
    """Whether a socket is bound to the port (UDP) or listens on it (TCP), read from the kernel's own
    table: a probe socket could take the port before the slave binds it."""
    table = Path("/proc/net/udp" if transport == "udp" else "/proc/net/tcp").read_text().splitlines()[1:]
    for line in table:
        local, state = line.split()[1], line.split()[3]
        if int(local.split(":")[1], 16) == port and (transport == "udp" or state == "0A"):
            return True
    return False


@contextmanager
def running_slave(transport: str, folder: Path) -> Iterator[Slave]:
    """Starts the slave in ``folder`` (fresh: it keeps its calibration in a .bin there), waits until it
    listens, and stops it with SIGTERM (SIGKILL after 5 s)."""
    shared = require_slaves()
    folder.mkdir(parents=True, exist_ok=True)
    # The slave writes its A2L only on the first CONNECT (or at exit); the shared copy is that file as
    # written (its addresses are relative to the slave's base, so the same on every start).
    shutil.copy(shared / "XCP_104.aml", folder / "XCP_104.aml")
    shutil.copy(shared / A2L_NAMES[transport], folder / A2L_NAMES[transport])
    port = PORTS[transport]
    with open(f"/tmp/coldphase-xcplite-{port}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        slave = Slave(transport, port, folder, _spawn(transport, folder))
        try:
            _wait_until_ready(slave)
            yield slave
        finally:
            stop_slave(slave.process, 5)


def stop_slave(process: subprocess.Popen, wait_s: float = 10) -> None:
    """SIGTERM (XCPlite writes its A2L and closes its socket), SIGKILL if it has not ended in ``wait_s``."""
    process.terminate()
    try:
        process.wait(wait_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def _spawn(transport: str, folder: Path) -> subprocess.Popen:
    return subprocess.Popen([str(SLAVES / BINARIES[transport])], cwd=folder,
                            stdout=(folder / "slave.log").open("a"), stderr=subprocess.STDOUT)


def _wait_until_ready(slave: Slave) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if slave.process.poll() is not None:
            raise RuntimeError(f"XCPlite exited with {slave.process.returncode}: "
                               f"{(slave.folder / 'slave.log').read_text(errors='replace')[-400:]}")
        if _listening(slave.transport, slave.port):
            return
        time.sleep(0.05)
    raise RuntimeError(f"XCPlite ({slave.transport}) not ready within {START_TIMEOUT_S:.0f} s")
