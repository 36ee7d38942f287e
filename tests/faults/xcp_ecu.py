"""The simulated ECU's XCP slave in a process of its own, on a given UDP port, ticking until killed.

    python xcp_ecu.py PORT SPEEDUP
Prints ``serving`` once the port is bound. A SIGKILL is the ECU's power cut: nothing is announced.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "xcp"))

from xcp_ecu_driver import EcuDriver  # noqa: E402

from daq.sim.ecu.a2l_gen import generate_a2l  # noqa: E402
from daq.sim.ecu.memory import EcuMemory  # noqa: E402
from daq.sim.ecu.xcp_slave import XcpSlave  # noqa: E402


def main(port: int, speedup: float) -> None:
    memory = EcuMemory()
    slave = XcpSlave(memory, generate_a2l())
    slave.serve_udp("127.0.0.1", port)
    print("serving", flush=True)
    EcuDriver(slave, memory, speedup).start()
    while True:
        time.sleep(3600)


if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]))
