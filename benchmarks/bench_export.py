"""Exporting an hour-long run: each format's wall time, CPU time and peak memory, beside reading the run.

The run is the simulated US06 (600 s of driving, the whole bus and both ECU rasters) six times
back to back, shifted in time: an hour of driving, ~1.3 M CAN frames and 390 k ECU samples,
written as ``daq record`` writes it. Each export runs as its own ``daq export`` process (as a user
runs it), measured by ``/usr/bin/time``-style rusage of the child: wall seconds, CPU seconds
(user + system) and peak RSS. Beside them, a process that only reads the run
(``coldphase.runfile.read_run``), so the ratios say what the export costs over the read.

Targets (issue 19): every export of the hour under 20 s and under 2 GB.

    python benchmarks/bench_export.py [--copies 6] [--formats foxglove,csv,parquet,mf4] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


TARGET_S = 20.0
TARGET_RSS_GB = 2.0


def write_hour(path: Path, copies: int) -> tuple[int, int]:
    """``copies`` x the simulated US06 back to back; returns (frames, samples)."""
    from coldphase import testsheet
    from coldphase.codec import DEFAULT_DBC
    from coldphase.records import FrameBatch, SignalBatch
    from coldphase.runfile import open_writer
    from daq.sim.ecu.signals import broadcast_frames, ecu_samples, test_metadata
    from daq.sim.simulator import SimConfig, simulate

    run = simulate(SimConfig(cycle="us06", ambient_degc=25.0, seed=1))
    frames, signals = broadcast_frames(run), ecu_samples(run)
    span = int(frames.timestamp_ns[-1] - frames.timestamp_ns[0]) + 1_000_000_000
    meta = testsheet.dumps(test_metadata(run))
    n_frames = n_samples = 0
    with open_writer(path, dbc=DEFAULT_DBC, test_toml=meta, recorder={"recorder": "bench_export"}) as writer:
        for k in range(copies):
            shift = k * span
            for start in range(0, len(frames), 10_000):
                part = frames.take(slice(start, start + 10_000))
                writer.write_frames(FrameBatch(part.timestamp_ns + shift, part.channel, part.arbitration_id,
                                               part.flags, part.dlc, part.data))
                n_frames += len(part)
            for batch in signals.values():
                writer.write_signals(SignalBatch(batch.raster, batch.names, batch.timestamp_ns + shift,
                                                 batch.values, batch.units))
                n_samples += len(batch)
    return n_frames, n_samples


READ_ONLY = "import sys; from coldphase.runfile import read_run; r = read_run(sys.argv[1]); print(len(r.frames))"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=6)
    parser.add_argument("--formats", default="foxglove,csv,parquet,mf4")
    parser.add_argument("--keep", type=Path, help="keep the run and the exports in this folder")
    args = parser.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="bench_export_"))
    folder.mkdir(parents=True, exist_ok=True)
    run = folder / "hour.mcap"
    frames, samples = write_hour(run, args.copies)
    print(f"run: {run.stat().st_size / 1e6:.1f} MB, {frames} frames, {samples} ECU samples "
          f"({args.copies} x US06 = {args.copies * 600 / 3600:.1f} h of driving)")
    # Measured one at a time, each in a fresh child, so that ru_maxrss is that child's.
    rows = [("read only", *_isolated([sys.executable, "-c", READ_ONLY, str(run)]), run)]
    suffix = {"foxglove": ".mcap", "csv": ".csv", "parquet": ".parquet", "mf4": ".mf4"}
    for fmt in args.formats.split(","):
        out = folder / f"hour_export{suffix[fmt]}"
        command = [sys.executable, "-m", "daq.cli", "export", str(run), str(out), "--to", fmt, "--quiet"]
        rows.append((fmt, *_isolated(command), out))
    read_wall = rows[0][1]
    print(f"\n{'what':<10} {'wall s':>7} {'CPU s':>7} {'peak GB':>8} {'x read':>7} {'out MB':>8}  target")
    ok = True
    for name, wall, cpu, rss, out in rows:
        meets = name == "read only" or (wall < TARGET_S and rss < TARGET_RSS_GB)
        ok &= meets
        print(f"{name:<10} {wall:7.1f} {cpu:7.1f} {rss:8.2f} {wall / read_wall:7.1f} {out.stat().st_size / 1e6:8.1f}  "
              f"{'' if name == 'read only' else ('met' if meets else 'MISSED')}")
    print(f"\nload average during the run: {os.getloadavg()[0]:.1f} (2 cores)")
    return 0 if ok else 1


def _isolated(command: list[str]) -> tuple[float, float, float]:
    """Measure in a grandchild, so the peak RSS is this command's alone (RUSAGE_CHILDREN keeps the maximum)."""
    probe = ("import json, resource, subprocess, sys, time; c = json.loads(sys.argv[1]); t = time.perf_counter(); "
             "subprocess.run(c, check=True, stdout=subprocess.DEVNULL); w = time.perf_counter() - t; "
             "u = resource.getrusage(resource.RUSAGE_CHILDREN); "
             "print(w, u.ru_utime + u.ru_stime, u.ru_maxrss / 1e6)")
    import json
    done = subprocess.run([sys.executable, "-c", probe, json.dumps(command)], check=True, capture_output=True, text=True)
    wall, cpu, rss = (float(x) for x in done.stdout.split())
    return wall, cpu, rss


if __name__ == "__main__":
    sys.exit(main())
