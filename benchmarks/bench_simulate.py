"""How fast the simulated vehicle runs: physics alone, and a whole FTP-75 published at 50x.

Target (issue 2): a whole FTP-75 simulates at 50x in under a minute on a 2-core machine,
i.e. the publisher keeps pace with 50x real time (~12,000 frames/s) over the whole test.

    python benchmarks/bench_simulate.py [--speedup 50]
"""

from __future__ import annotations

import argparse
import resource
import socket
import struct
import subprocess
import sys
import time

from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate

GROUP, PORT = "239.74.163.9", 43113


def listener() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 * 1024 * 1024)
    sock.bind(("", PORT))
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                    struct.pack("4sl", socket.inet_aton(GROUP), socket.INADDR_ANY))
    sock.settimeout(2.0)
    return sock


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speedup", type=float, default=50.0)
    args = parser.parse_args()

    t = time.perf_counter()
    run = simulate(SimConfig())
    physics_s = time.perf_counter() - t
    t = time.perf_counter()
    expected = len(broadcast_frames(run))
    frames_s = time.perf_counter() - t
    print(f"physics of a whole FTP-75 (2474 s at 10 Hz): {physics_s:.2f} s; "
          f"encoding its {expected} frames: {frames_s:.2f} s")

    sock = listener()
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "daq.cli", "simulate", "--interface", "udp_multicast",
                             "--channel", GROUP, "--speedup", str(args.speedup), "--quiet"])
    received = 0
    while True:
        try:
            sock.recv(256)
            received += 1
        except TimeoutError:
            if proc.poll() is not None:
                break
    wall_s = time.perf_counter() - t - 2.0   # minus the listener's closing time-out
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = usage.ru_utime + usage.ru_stime
    print(f"FTP-75 published at {args.speedup:g}x: {wall_s:.1f} s wall (target < 60 s), "
          f"ideal {2474 / args.speedup:.1f} s; simulator CPU {cpu_s:.1f} s ({100 * cpu_s / wall_s:.0f} % of a core); "
          f"frames received {received} of {expected}")
    return 0 if proc.returncode == 0 and wall_s < 60 else 1


if __name__ == "__main__":
    sys.exit(main())
