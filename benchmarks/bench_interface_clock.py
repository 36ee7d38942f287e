"""What putting an adapter's own clock on the recorder's costs the recorder (daq/sources/can/interface_clock.py).

A bus at 8,000 frames/s read 20 times a second through python-can's recv (400 frames a read) for an hour:
the CPU of ``InterfaceClock.on_host_clock`` per read, against that of turning the read's messages into
columns (``messages_to_frames``, which every python-can backend pays anyway), side by side in one run.
Usage: python benchmarks/bench_interface_clock.py [--minutes 60]
"""

from __future__ import annotations

import argparse
import time

import can
import numpy as np

from daq.sources.can.interface_clock import InterfaceClock
from daq.sources.can.rx_python_can import messages_to_frames

READS_PER_S = 20
FRAMES_PER_READ = 400
WRAP_NS = 2**32 * 1_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    reads = int(parser.parse_args().minutes * 60 * READS_PER_S)
    messages = [can.Message(arbitration_id=0x100 + k % 40, data=bytes(8), timestamp=1.0)
                for k in range(FRAMES_PER_READ)]
    spacing = 10**9 // (READS_PER_S * FRAMES_PER_READ)
    clock, host0 = InterfaceClock(), 1_798_000_000 * 10**9
    clock_s, columns_s = np.empty(reads), np.empty(reads)
    for k in range(reads):
        arrival = host0 + k * (10**9 // READS_PER_S) + np.arange(FRAMES_PER_READ, dtype=np.int64) * spacing
        adapter = (arrival - host0 + 4_000 * 10**9) % WRAP_NS  # a gs_usb counter, wrapping 295 s in
        start = time.process_time()
        messages_to_frames(messages, 0)
        middle = time.process_time()
        clock.on_host_clock(adapter, np.full(FRAMES_PER_READ, arrival[-1] + 100_000))
        clock_s[k], columns_s[k] = time.process_time() - middle, middle - start
    last = slice(-READS_PER_S * 60, None)  # the last minute: the clock map's window is full by then
    print(f"{reads} reads of {FRAMES_PER_READ} frames ({reads / READS_PER_S / 60:.0f} min at "
          f"{READS_PER_S * FRAMES_PER_READ} frames/s), the last minute's mean per read:")
    columns = columns_s[last].mean()
    print(f"  messages -> columns   {columns * 1e3:6.3f} ms  ({columns * READS_PER_S:.1%} of a core)")
    print(f"  interface clock       {clock_s[last].mean() * 1e3:6.3f} ms  ({clock_s[last].mean() * READS_PER_S:.1%} "
          f"of a core; {clock_s[last].mean() / columns_s[last].mean():.2f} x the columns)")


if __name__ == "__main__":
    main()
