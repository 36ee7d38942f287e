"""kill -9 of the real ``daq record`` at seeded random moments: nothing that was on disk before the kill is lost.

Each trial: ``daq record`` (MCAP or MF4, alternating) on a udp_multicast bus of its own, a separate
sender putting 10,000 known frames on it at 10,000 frames/s, a SIGKILL at a random moment between
0.1 s and 3.5 s after the sender started (the last 4 trials: 0-1 s after every frame was on disk, which
the recorder's flush every second brings about without closing the file). Just before the kill the file
is opened by the real reader (what was flushed: on disk for sure); after it, ``daq recover`` must give
back at least that many frames, exactly the first ones sent, byte for byte, and close the file; the
last 4 trials every frame.
"""

from __future__ import annotations

import random
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from coldphase.runfile import read_run
from tests.helpers.faults import BUS, bus_env
from tests.helpers.frames import as_batch, assert_same_frames, mixed
from tests.helpers.paths import DBC
from tests.helpers.processes import daq, frames_on_disk, start_record, start_sender, wait_for_frames

TRIALS, SETTLED, N, RATE, SEED, PARALLEL = 20, 4, 10_000, 10_000, 2026, 4
pytestmark = pytest.mark.timeout(600)


def _trial(tmp_path, trial: int, delay: float, want) -> tuple[float, int, int]:
    env = bus_env()
    out = tmp_path / f"kill{trial}.{'mcap' if trial % 2 == 0 else 'mf4'}"
    recorder = start_record(out, *BUS, "--dbc", str(DBC), "--quiet", env=env)
    sender = start_sender("mixed", N, BUS[-1], env, rate=RATE)
    started = time.monotonic()
    settled = trial >= TRIALS - SETTLED  # the last trials: killed `delay` after the whole burst was on disk
    try:
        if settled:
            sender.wait(120)
            wait_for_frames(out, N)  # flushed without closing; how soon, on a loaded machine, is not ours
            time.sleep(delay)
        else:
            time.sleep(max(0.0, delay - (time.monotonic() - started)))
        before = frames_on_disk(out)
        recorder.kill()
        recorder.wait(30)
    finally:
        sender.wait(60)
    assert recorder.returncode == -9
    done = daq("recover", str(out))
    assert done.returncode == 0, done.stderr
    run = read_run(out)
    assert run.complete, (trial, run.notes)
    got = len(run.frames)
    assert got >= before, (trial, delay, got, before)
    assert_same_frames(run.frames, want.take(slice(0, got)))  # a clean prefix, nothing reordered or damaged
    if settled:
        assert got == N, (trial, delay, got)
    return delay, before, got


def test_kill_9_at_random_moments_loses_nothing_flushed(tmp_path, fault_row):
    rng = random.Random(SEED)
    delays = [rng.uniform(0.1, 3.5) if i < TRIALS - SETTLED else rng.uniform(0.0, 1.0) for i in range(TRIALS)]
    want = as_batch(mixed(N))
    with ThreadPoolExecutor(PARALLEL) as pool:  # separate buses; the box has 2 cores, mostly waiting here
        outcomes = list(pool.map(lambda i: _trial(tmp_path, i, delays[i], want), range(TRIALS)))
    kept_all = sum(1 for _, before, got in outcomes if got >= before)
    assert kept_all == TRIALS
    mid = sum(1 for _, _, got in outcomes if got < N)
    fault_row("kill9", f"`daq record` killed with SIGKILL at a random moment (seed {SEED}): {TRIALS - SETTLED} "
              f"trials 0.1-3.5 s into a {N:,}-frame burst at {RATE:,}/s, {SETTLED} trials 0-1 s after all of it was "
              "on disk; MCAP and MF4 alternating", TRIALS,
              f"{kept_all}/{TRIALS} trials: every frame on disk before the kill, as an exact prefix of what was sent; "
              f"all {N:,} in the {SETTLED} trials killed after the burst",
              "killed (-9); `daq recover` exit 0, file complete")
    print(f"kill -9: {TRIALS} trials, {mid} killed mid-stream, "
          + ", ".join(f"{d:.1f}s:{b}->{g}" for d, b, g in outcomes))
