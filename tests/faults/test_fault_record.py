"""``daq record`` against a really full disk (a small tmpfs) and a flood of ids the DBC does not know."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest

from coldphase.errors import EXIT_DISK, EXIT_INTERRUPTED
from coldphase.runfile import read_run
from tests.helpers.faults import BUS, bus_env
from tests.helpers.frames import as_batch, assert_same_frames
from tests.helpers.paths import DBC
from tests.helpers.processes import daq, one_line_error, start_record, start_sender, stop
from tests.helpers.sender import frames as sender_frames

pytestmark = pytest.mark.timeout(300)
TMPFS_BYTES = 3 * 1024 * 1024


@pytest.fixture
def small_tmpfs(tmp_path):
    """A 3 MiB tmpfs: writes past it fail with ENOSPC, as on a full lab disk."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={TMPFS_BYTES}", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_tmpfs_stops_with_exit_6_and_a_valid_file(small_tmpfs, tmp_path, fault_row):
    env = bus_env()
    n = 400_000
    want = as_batch(sender_frames("random", n))
    kept = {}
    for suffix in ("mcap", "mf4"):
        out = small_tmpfs / f"full.{suffix}"
        recorder = start_record(out, *BUS, "--dbc", str(DBC), "--quiet", env=env)
        sender = start_sender("random", n, BUS[-1], env, rate=20_000)
        try:
            _, err = recorder.communicate(timeout=120)
        finally:
            sender.kill()
            sender.communicate()
        assert recorder.returncode == EXIT_DISK, err
        line = one_line_error(err)
        assert "Traceback" not in err and "daq recover" in line, line
        run = read_run(out)  # the MCAP, or the MF4's journal (no room to convert it)
        got = len(run.frames)
        assert got > 10_000, got
        assert_same_frames(run.frames, want.take(slice(0, got)))  # what was flushed, exactly
        rebuilt = tmp_path / f"rebuilt.{suffix}"
        done = daq("recover", str(out), "--out", str(rebuilt))
        assert done.returncode == 0, done.stderr
        assert read_run(rebuilt).complete and len(read_run(rebuilt).frames) == got
        kept[suffix] = got
        for leftover in small_tmpfs.iterdir():
            leftover.unlink()
    fault_row("disk_full_tmpfs", f"disk full: `daq record` on a real {TMPFS_BYTES // 2**20} MiB tmpfs "
              "(MCAP; MF4 whose journal cannot be converted)", 2,
              "> 10,000 frames of incompressible payloads readable, an exact prefix of what was sent; "
              "`daq recover --out` elsewhere closes it with the same count",
              "exit 6, one line naming `daq recover`, no traceback")
    print("disk full:", kept)


def test_a_flood_of_unknown_ids_is_recorded_and_counted(tmp_path, fault_row):
    env = bus_env()
    n = 40_000
    out = tmp_path / "flood.mcap"
    recorder = start_record(out, *BUS, "--dbc", str(DBC), env=env)
    sender = start_sender("random", n, BUS[-1], env, rate=20_000)
    sender.communicate(timeout=120)
    time.sleep(1.5)
    code, err = stop(recorder, signal.SIGINT)
    assert code == EXIT_INTERRUPTED and "Traceback" not in err, err
    run = read_run(out)
    assert run.complete
    assert_same_frames(run.frames, as_batch(sender_frames("random", n)))
    unknown = run.quality["unknown_ids"]
    assert len(unknown) == 64 and sum(unknown.values()) == n
    assert run.quality["frames"] == n
    fault_row("unknown_flood", f"a flood of ids not in the DBC ({n:,} frames, 64 ids, 20,000/s), stopped by Ctrl-C",
              1, f"all {n:,} frames, byte for byte", "exit 130, file complete, each id counted in `unknown_ids`")
