"""Times of ``daq calibrate`` on a 1 MB ECU image with 5,000 parameters: open it (every parameter read,
``--get all``), compare it with a copy one parameter apart (``--diff``), and download it to the simulated
ECU's working page over UDP (``--download``: DOWNLOAD in master block mode, then BUILD_CHECKSUM).

The A2L is the simulated ECU's with its calibration segment grown to 1 MB and COUNT generated
CHARACTERISTICs in it (VALUE, VAL_BLK of 16, CURVE of 16 and MAP of 8 x 8 on fixed axes, in turn);
the slave, its own process, is the simulated ECU with a 1 MB reference page. Each command runs in a fresh
process (what a user's call costs), after one call has filled the A2L cache; each is timed as wall and as the
process's CPU (user + system, from the OS's accounting of the finished child: the machine may be shared).
Usage: python benchmarks/bench_calibrate_image.py [--count 5000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SEGMENT = 0x100000  # 1 MB
SLAVE = """
import sys, time
from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.calibration import CAL_BASE, CAL_SIZE, EPK_ADDRESS, EPK_TEXT, reference_image
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from daq.sim.ecu.xcp_slave.cal_pages import CalibrationPages
reference = bytearray(int(sys.argv[1]))
reference[:CAL_SIZE] = reference_image()
reference[EPK_ADDRESS - CAL_BASE:EPK_ADDRESS - CAL_BASE + len(EPK_TEXT)] = EPK_TEXT.encode()  # inside the segment
slave = XcpSlave(EcuMemory(), generate_a2l(), CalibrationPages(bytes(reference)))
print(slave.serve_udp("127.0.0.1", 0), flush=True)
time.sleep(3600)
"""


def big_calibration_a2l(count: int) -> str:
    """The simulated ECU's A2L, its EcuCal segment 1 MB, with ``count`` generated parameters in it."""
    from tests.helpers.calibration_a2l import generated_calibration_a2l

    try:
        return generated_calibration_a2l(count, SEGMENT, name="Bench_{i:05d}")
    except ValueError as e:
        raise SystemExit(str(e)) from None


def big_image(path: Path) -> None:
    """The segment as Intel HEX: the car's own data, the EPK, zeros (every generated parameter's 0) after."""
    import bincopy

    from daq.sim.ecu.calibration import CAL_BASE, EPK_ADDRESS, EPK_TEXT, reference_image

    data = bytearray(SEGMENT)
    data[:len(reference_image())] = reference_image()
    epk = EPK_TEXT.encode("latin-1")
    data[EPK_ADDRESS - CAL_BASE:EPK_ADDRESS - CAL_BASE + len(epk)] = epk
    image = bincopy.BinFile()
    image.add_binary(bytes(data), CAL_BASE)
    path.write_text(image.as_ihex())


def _children_cpu() -> float:
    used = resource.getrusage(resource.RUSAGE_CHILDREN)
    return used.ru_utime + used.ru_stime


def timed(*args: str) -> tuple[float, subprocess.CompletedProcess, float]:
    """(wall seconds, the finished process, its CPU seconds: user + system)."""
    start, cpu = time.perf_counter(), _children_cpu()
    done = subprocess.run([sys.executable, "-m", "daq.cli", "calibrate", *args], cwd=ROOT, capture_output=True,
                          text=True)
    return time.perf_counter() - start, done, _children_cpu() - cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=5000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        a2l, image, changed = Path(folder) / "big.a2l", Path(folder) / "big.hex", Path(folder) / "changed.hex"
        a2l.write_text(big_calibration_a2l(args.count), encoding="latin-1")
        big_image(image)
        base = ["--a2l", str(a2l)]
        first, done, _ = timed(*base, "--image", str(image), "--get", "Bench_00000")
        assert done.returncode == 0, done.stderr
        print(f"A2L with {args.count} parameters: {a2l.stat().st_size / 1e6:.1f} MB, image "
              f"{image.stat().st_size / 1e6:.1f} MB of Intel HEX for {SEGMENT} bytes; first call (parse into the "
              f"cache) {first:.2f} s")
        done = timed(*base, "--image", str(image), "--set", "Bench_00004=7", "--out", str(changed))[1]
        assert done.returncode == 0, done.stderr
        slave = subprocess.Popen([sys.executable, "-c", SLAVE, str(SEGMENT)], cwd=ROOT, stdout=subprocess.PIPE,
                                 text=True)
        try:
            xcp = ["--xcp", "udp", "--xcp-host", "127.0.0.1", "--xcp-port", slave.stdout.readline().strip()]
            cases = {"open (--get all)": [*base, "--image", str(image), "--get", "all"],
                     "diff (image vs image, 1 differs)": [*base, "--diff", str(image), str(changed)],
                     "download (1 MB + BUILD_CHECKSUM)": [*base, *xcp, "--download", str(image)]}
            for label, call in cases.items():
                times, cpus = [], []
                for _ in range(args.repeat):
                    seconds, done, cpu = timed(*call)
                    assert done.returncode in (0, 1), done.stderr
                    times.append(seconds)
                    cpus.append(cpu)
                print(f"{label}: median {statistics.median(times):.2f} s wall (min {min(times):.2f}, "
                      f"max {max(times):.2f}, {args.repeat} runs), CPU (user + sys) median "
                      f"{statistics.median(cpus):.2f} s (min {min(cpus):.2f}, max {max(cpus):.2f})")
        finally:
            slave.kill()
            slave.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
