"""``daq record`` on a real SocketCAN vcan0, inside the QEMU guest of tests/vm (our kernel has no CAN).

Runs tests/vm/guest/test_record_vcan.py there: ``daq simulate`` and ``daq record`` as separate
processes, every frame checked, kernel timestamps, FD and error frames, link down / interface
deleted and back, a really full filesystem (ENOSPC). Skips only when QEMU cannot run on this machine.
"""

from __future__ import annotations

import re
import sys

import numpy as np
import pytest

from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate
from tests.vm.harness import REPO_ROOT, require_vm, run_in_vm

VM_TIMEOUT_S = 1500  # TCG: seconds per Python start; the guest tests took 10 min at load 12-20 on 2 cores
GUEST_TESTS = "tests/vm/guest/test_record_vcan.py"


@pytest.mark.vm
@pytest.mark.slow
@pytest.mark.timeout(VM_TIMEOUT_S + 300)  # + a first-time image build
def test_daq_record_on_vcan0_in_vm(tmp_path, record_property):
    require_vm()
    frames = broadcast_frames(simulate(SimConfig(cycle="us06")))  # the guest's expected frames, made here
    expected = tmp_path / "us06-frames.npz"
    np.savez(expected, timestamp_ns=frames.timestamp_ns, channel=frames.channel, arbitration_id=frames.arbitration_id,
             flags=frames.flags, dlc=frames.dlc, data=frames.data)
    result = run_in_vm(
        [sys.executable, "-m", "pytest", GUEST_TESTS, "-q", "-rs", "-s", "-p", "no:cacheprovider",
         "-p", "pytest_timeout", "--durations=10"],
        timeout_s=VM_TIMEOUT_S, cwd=REPO_ROOT,
        env={"PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1", "COLDPHASE_VM_US06": str(expected),
             "PYTHONPATH": str(REPO_ROOT / "tests" / "vm" / "without_asammdf")},  # ~40 s of imports a process
    )
    report = " ".join(line for line in result.stdout.splitlines() if line.startswith("VM_RECORD"))
    if result.timing:
        report += f" (VM boot {result.timing.boot_s:.0f} s, guest tests {result.timing.command_s:.0f} s)"
    record_property("vm_record", report)
    print(report)
    assert not result.timed_out, f"the VM did not finish within {VM_TIMEOUT_S} s:\n{result.stdout}\n{result.stderr}"
    assert not result.vm_failed, f"the VM failed:\n{result.stderr}"
    assert result.returncode == 0, f"guest tests failed (exit {result.returncode}):\n{result.stdout}\n{result.stderr}"
    passed = re.search(r"(\d+) passed", result.stdout)
    assert passed and int(passed.group(1)) == 3 and "skipped" not in result.stdout, result.stdout
