"""Decoding a whole FTP-75 raw log: postproc's vectorized decode against cantools per frame, in one run.

The log is the simulated vehicle's broadcast traffic of one FTP-75 (~605k frames over
6 ids, 3075 s with the soak). Times are CPU seconds of this process (best of R), so
engineers' other jobs on the machine do not count: user + system for the rate against
cantools, user alone for the growth (see ``_user_s``). cantools' ``decode_message`` is timed frame by frame on
a slice of it (its rate does not depend on the slice); ``postproc.pipeline.decode.decode``, with
its checksum, DLC, counter and range checks, on the whole log. Then the same log
repeated 4 and 16 times back to back (shifted in time) shows how the cost grows.

Targets (issue 3): >= 20 x cantools' frames/s; cost per frame at 16 x within 1.5 x of 1 x
(linear growth with memory effects: even with caches evicted, a 1 x log's columns are small
enough to be reused from the allocator; quadratic growth would be 16 x).

    python benchmarks/bench_decode.py [--cantools-frames N] [--repeat R]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from collections.abc import Callable

import numpy as np

from coldphase.codec import load_dbc
from coldphase.records import FrameBatch
from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate
from postproc.pipeline.decode import decode

TARGET_RATIO = 20.0
LINEARITY_LIMIT = 1.5
SCALES = (1, 4, 16)
EVICT_BYTES = 1 << 30


def _user_s() -> float:
    """User CPU seconds of this process. System time is left out: it is the kernel zeroing fresh
    pages for large arrays, which on this shared VM costs up to 40 us a fault under load and
    says nothing about the algorithm's growth (`/usr/bin/time` shows it when wanted)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_utime


def ftp75_log() -> FrameBatch:
    return broadcast_frames(simulate(SimConfig(ambient_degc=25.0, seed=1)))


def repeated(frames: FrameBatch, times: int) -> FrameBatch:
    span = int(frames.timestamp_ns[-1] - frames.timestamp_ns[0]) + 10_000_000_000
    copies = [FrameBatch(frames.timestamp_ns + k * span, frames.channel, frames.arbitration_id, frames.flags,
                         frames.dlc, frames.data) for k in range(times)]
    return FrameBatch.concat(copies)


def cantools_rate(frames: FrameBatch, n: int) -> float:
    db = load_dbc()
    ids = frames.arbitration_id[:n].tolist()
    payloads = [bytes(row) for row in frames.data[:n]]
    start = time.process_time()
    for frame_id, payload in zip(ids, payloads):
        db.decode_message(frame_id, payload)
    return n / (time.process_time() - start)


def _evict_caches() -> None:
    """Stream a buffer larger than the L3 cache through, so every size starts from main memory
    (a 1 x log would otherwise be timed from cache and a 16 x one not)."""
    np.ones(EVICT_BYTES // 8).sum()


def ours_seconds(frames: FrameBatch, repeat: int, clock: Callable[[], float] = time.process_time) -> float:
    db = load_dbc()
    origin = int(frames.timestamp_ns[0])
    times = []
    for _ in range(repeat):
        _evict_caches()
        start = clock()
        decode(frames, {}, db, origin)
        times.append(clock() - start)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cantools-frames", type=int, default=200_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    log = ftp75_log()
    ours_s = ours_seconds(log, args.repeat)
    reference = cantools_rate(log, min(args.cantools_frames, len(log)))
    ours = len(log) / ours_s
    ratio = ours / reference
    print(f"FTP-75 raw log: {len(log):,} frames, {len(np.unique(log.arbitration_id))} ids")
    print(f"  cantools decode_message, per frame : {reference / 1e3:9.0f} k frames/s "
          f"(whole log {len(log) / reference:.2f} s)")
    print(f"  postproc decode (checks included)  : {ours / 1e3:9.0f} k frames/s (whole log {ours_s * 1e3:.0f} ms)")
    print(f"  ratio {ratio:.1f} x (target >= {TARGET_RATIO:g} x)")
    per_frame = {}
    for scale in SCALES:
        frames = repeated(log, scale)
        seconds = ours_seconds(frames, max(3, args.repeat // scale), _user_s)
        per_frame[scale] = seconds / len(frames)
        print(f"  {scale:2d} x log: {len(frames):>11,} frames in {seconds:6.2f} s user CPU, "
              f"{per_frame[scale] * 1e9:6.1f} ns/frame")
    growth = per_frame[SCALES[-1]] / per_frame[SCALES[0]]
    print(f"  cost per frame at {SCALES[-1]} x / 1 x: {growth:.2f} (limit {LINEARITY_LIMIT})")
    ok = ratio >= TARGET_RATIO and growth <= LINEARITY_LIMIT
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
