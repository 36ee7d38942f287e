"""The simulated ECU's XCP slave in a process of its own, on a given UDP port, ticking until killed.

    python -m tests.helpers.xcp_ecu PORT SPEEDUP
Prints ``serving`` once the port is bound. A SIGKILL is the ECU's power cut: nothing is announced.
"""

from __future__ import annotations

import sys
import time

from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave
from tests.helpers.xcp_ecu_driver import EcuDriver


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
