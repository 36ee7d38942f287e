"""Run commands inside the QEMU guest that has a real SocketCAN vcan0 (see tests/vm/README.md).

    from tests.vm.harness import require_vm, run_in_vm

    def test_something_on_real_socketcan():
        require_vm()                                  # builds the image once, or skips
        result = run_in_vm(["bash", "-c", "daq simulate ... & daq record ...; wait"], timeout_s=240)
        assert result.returncode == 0, result.stderr

The guest shares the host's whole filesystem (9p) and runs the command in a chroot of it with
the host's Python, in the repo root by default, as root, with vcan0 up; files it writes are
the host's files (paths under the host's /tmp work, e.g. pytest's ``tmp_path``). Python under
QEMU's TCG runs 30-100x slower than on the host: budget ~10 s per process start for Python
with python-can, ~40 s more when it imports asammdf.
"""

from __future__ import annotations

import math
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

VM_DIR_HERE = Path(__file__).resolve().parent
REPO_ROOT = VM_DIR_HERE.parents[1]
RUN_IN_VM = VM_DIR_HERE / "run-in-vm.sh"
BUILD_VM = VM_DIR_HERE / "build-vm.sh"

# run-in-vm.sh's own exit statuses (anything else is the command's)
EXIT_TIMEOUT = 124
EXIT_VM_FAILED = 125

_TIMING = re.compile(r"run-in-vm: .*boot ([\d.]+) s, command ([\d.]+) s, total ([\d.]+) s")


class VMUnavailable(Exception):
    """QEMU cannot run on this machine (not x86_64 Linux, or qemu missing and not installable)."""


@dataclass
class VMTiming:
    boot_s: float      # QEMU start until the command starts in the guest
    command_s: float   # the command, plus guest power-off
    total_s: float


class VMResult(subprocess.CompletedProcess):
    """A CompletedProcess (stdout/stderr as text) plus what run-in-vm.sh measured."""

    @property
    def timing(self) -> VMTiming | None:
        match = _TIMING.search(self.stderr or "")
        return VMTiming(*(float(g) for g in match.groups())) if match else None

    @property
    def timed_out(self) -> bool:
        return self.returncode == EXIT_TIMEOUT

    @property
    def vm_failed(self) -> bool:
        return self.returncode == EXIT_VM_FAILED


def vm_unavailable_reason() -> str | None:
    """Why the VM cannot run here at all, or None when it can (or can be installed)."""
    if sys.platform != "linux" or platform.machine() != "x86_64":
        return f"the SocketCAN VM needs an x86_64 Linux host (this is {sys.platform}/{platform.machine()})"
    if os.environ.get("COLDPHASE_IN_VM") == "1":
        return "already inside the SocketCAN VM (no nested QEMU)"
    if shutil.which("qemu-system-x86_64") is None and not (os.geteuid() == 0 and shutil.which("apt-get")):
        return "qemu-system-x86_64 is not installed and cannot be installed here (needs root and apt-get)"
    return None


_image_ready = False


def ensure_vm_image(timeout_s: float = 900) -> None:
    """Build the VM image if it is missing or stale (tests/vm/build-vm.sh; a no-op when current).

    Raises VMUnavailable when QEMU cannot run here, RuntimeError when the build fails otherwise.
    """
    global _image_ready
    if _image_ready:
        return
    reason = vm_unavailable_reason()
    if reason:
        raise VMUnavailable(reason)
    try:
        proc = subprocess.run(["bash", str(BUILD_VM), "--quiet"], capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as error:
        raise RuntimeError(f"tests/vm/build-vm.sh did not finish within {timeout_s:.0f} s") from error
    if proc.returncode != 0:
        message = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        if shutil.which("qemu-system-x86_64") is None:
            raise VMUnavailable(f"qemu-system-x86_64 could not be installed: {message}")
        raise RuntimeError(f"building the VM image failed: {proc.stderr.strip()}")
    _image_ready = True


def require_vm() -> None:
    """In a test: make sure the image exists, or skip the test with the reason it cannot run."""
    import pytest

    try:
        ensure_vm_image()
    except VMUnavailable as error:
        pytest.skip(str(error))


def run_in_vm(
    command: list[str],
    timeout_s: float,
    *,
    env: dict[str, str] | None = None,
    cwd: str | os.PathLike[str] | None = None,
    cpus: int | None = None,
    memory_mib: int | None = None,
    console_log: str | os.PathLike[str] | None = None,
) -> VMResult:
    """Boot the VM, run ``command`` in it (vcan0 up), return its exit status and output.

    ``timeout_s`` bounds the whole VM (boot included); when it runs out QEMU is killed and the
    result has ``returncode == 124``; 125 means the VM itself failed (see ``stderr``, which ends
    with the console log's last lines). ``env`` adds variables to the guest's environment (only
    PATH, HOME, locale, virtualenv/pyenv and COLDPHASE_* variables pass through by default).
    """
    if not command:
        raise ValueError("run_in_vm needs a command")
    ensure_vm_image()
    args = ["bash", str(RUN_IN_VM), "--no-build", "--timeout", str(max(1, math.ceil(timeout_s)))]
    if cwd is not None:
        args += ["--cwd", str(cwd)]
    if cpus is not None:
        args += ["--cpus", str(cpus)]
    if memory_mib is not None:
        args += ["--memory", str(memory_mib)]
    if console_log is not None:
        args += ["--console-log", str(console_log)]
    for name, value in (env or {}).items():
        args += ["--env", f"{name}={value}"]
    args += ["--", *[str(part) for part in command]]
    # Own session, so a stuck run can be killed with everything it started (qemu, tail).
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=timeout_s + 30)  # run-in-vm.sh stops itself first
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        stderr += f"\nharness: run-in-vm.sh did not stop {timeout_s + 30:.0f} s after start; killed it\n"
        return VMResult(args, EXIT_TIMEOUT, stdout, stderr)
    except BaseException:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait()
        raise
    return VMResult(args, proc.returncode, stdout, stderr)
