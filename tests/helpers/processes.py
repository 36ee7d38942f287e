"""Running ``daq record``, ``daq simulate`` and the test sender as the separate processes they are in a lab."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.helpers.paths import REPO

SENDER = (sys.executable, "-m", "tests.helpers.sender")  # run from the repo root


def daq(*args: str, env: dict[str, str] | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "daq.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=REPO)


def start_record(out: Path, *args: str, env: dict[str, str] | None, start_s: float = 60,
                 **popen: object) -> subprocess.Popen:
    """``daq record`` in the background; returns once its file exists, i.e. once the bus is open."""
    process = subprocess.Popen([sys.executable, "-m", "daq.cli", "record", "--out", str(out), *args],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO,
                               **popen)
    journal = out.with_name(out.name + ".journal.mcap")
    deadline = time.monotonic() + start_s
    while not (out.exists() or journal.exists()):
        if process.poll() is not None:
            raise AssertionError(f"daq record exited with {process.returncode}: {process.stderr.read()}")
        if time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f"daq record did not create its file within {start_s:g} s")
        time.sleep(0.05)
    return process


def stop(process: subprocess.Popen, how: signal.Signals = signal.SIGTERM, timeout: float = 60) -> tuple[int, str]:
    """Send ``how``; the exit status and what the process wrote on stderr."""
    process.send_signal(how)
    _, err = process.communicate(timeout=timeout)
    return process.returncode, err


def send(kind: str, n: int, group: str, env: dict[str, str], rate: float = 0.0) -> str:
    """Run the test sender to the end; its report line."""
    done = subprocess.run([*SENDER, kind, str(n), group, str(rate)],
                          capture_output=True, text=True, env=env, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()[-1]


def start_sender(kind: str, n: int, group: str, env: dict[str, str], rate: float = 0.0) -> subprocess.Popen:
    """The test sender in the background; returns once it has begun sending."""
    process = subprocess.Popen([*SENDER, kind, str(n), group, str(rate)],
                               stdout=subprocess.PIPE, text=True, env=env, cwd=REPO)
    assert process.stdout.readline().strip() == "sending"
    return process


def frames_on_disk(path: Path) -> int:
    """Frames a reader finds in a file still being written (0 before its first flush)."""
    from coldphase.runfile import read_run

    try:
        return len(read_run(path).frames)
    except Exception:  # noqa: BLE001 - the file may not hold a readable record yet
        return 0


def wait_for_frames(path: Path, n: int, timeout_s: float = 60) -> None:
    """Until ``n`` frames are on disk. The recorder flushes every second, but when it gets the CPU
    to do so on a loaded machine is not the test's to assert."""
    deadline = time.monotonic() + timeout_s
    while frames_on_disk(path) < n:
        if time.monotonic() > deadline:
            raise AssertionError(f"{path.name}: fewer than {n} frames on disk after {timeout_s:g} s")
        time.sleep(0.2)


def one_line_error(stderr: str) -> str:
    """The single line a user error prints; fails on a traceback or chatter."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]
