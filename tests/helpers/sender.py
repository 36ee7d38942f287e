"""A separate process that puts a known frame set on a python-can bus (the port comes from CAN_CONFIG).

    python -m tests.helpers.sender KIND N GROUP [RATE]     KIND: mixed | faulty | random
"""

from __future__ import annotations

import sys
import time

import can
import numpy as np

from tests.helpers.frames import faulty, mixed


def frames(kind: str, n: int) -> list[can.Message]:
    if kind == "mixed":
        return mixed(n)
    if kind == "faulty":
        return faulty()[0]
    if kind == "random":  # incompressible payloads: fills a disk fast
        rng = np.random.default_rng(3)
        return [can.Message(arbitration_id=0x100 + i % 64, data=rng.bytes(8), is_extended_id=False)
                for i in range(n)]
    raise SystemExit(f"unknown kind {kind}")


def main() -> None:
    kind, n, group = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    rate = float(sys.argv[4]) if len(sys.argv) > 4 else 0.0
    messages = frames(kind, n)
    bus = can.Bus(interface="udp_multicast", channel=group)
    print("sending", flush=True)
    t0 = time.perf_counter()
    try:
        for i, message in enumerate(messages):
            bus.send(message)
            if rate and i % 50 == 49:
                ahead = (i + 1) / rate - (time.perf_counter() - t0)
                if ahead > 0:
                    time.sleep(ahead)
    finally:
        bus.shutdown()
    print(f"sent {len(messages)}", flush=True)


if __name__ == "__main__":
    main()
