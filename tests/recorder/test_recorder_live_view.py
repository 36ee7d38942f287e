"""The live view: the numbers it shows are the recording's, and a real terminal gets it."""

from __future__ import annotations

import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

from tests.helpers.net import GROUP
from tests.helpers.frames import as_batch, faulty
from tests.helpers.paths import DBC, REPO
from tests.helpers.processes import send
from rich.console import Console

from coldphase.codec import load_dbc
from daq.recorder.checks import FrameChecker
from daq.recorder.live_view import LiveView, PlainProgress
from daq.recorder.session import Status


def _checker() -> FrameChecker:
    checker = FrameChecker(load_dbc(DBC))
    batch = as_batch(faulty()[0])
    batch.timestamp_ns[:] = range(len(batch))
    checker.check(batch)
    return checker


def test_the_table_shows_counts_problems_and_decoded_values() -> None:
    console = Console(width=200, record=True, force_terminal=False)
    view = LiveView("udp_multicast channel x", Path("runs/x.mcap"), load_dbc(DBC), console=console)
    console.print(view._render(Status(75.0, 810, 3, 0, 2_500_000, ["socketcan channel can1"], _checker())))
    text = console.export_text()
    assert "00:01:15" in text and "2.5 MB" in text and "810 frames" in text and "dropped 3" in text
    ems1 = next(line for line in text.splitlines() if line.startswith("0x0C0"))
    # 400 frames, 5 invalid (3 checksum + 2 DLC), 6 lost; EngSpeed = 0x0320 * 0.25 rpm
    assert ems1.split()[1:2] == ["EMS_1"] and " 400 " in ems1 and "     5 " in ems1 and "EMS_EngSpeed=200 rpm" in ems1
    assert ems1.split()[5] == "6"
    assert "unknown ids (1): 0x555" in text
    assert "socketcan channel can1 is DOWN" in text


def test_plain_progress_for_logs(capsys) -> None:
    progress = PlainProgress(every_s=0.0)
    progress.update(Status(12.0, 810, 0, 0, 1000, [], _checker()))
    line = capsys.readouterr().err.strip()
    assert line.startswith("00:00:12 810 frames") and "invalid 5, lost 6, dropped 0, unknown ids 1" in line


def test_a_terminal_gets_the_live_view(tmp_path, udp_env) -> None:
    """``daq record`` with its stderr on a pseudo-terminal draws the table while frames come in."""
    leader, follower = pty.openpty()
    out = tmp_path / "tty.mcap"
    process = subprocess.Popen([sys.executable, "-m", "daq.cli", "record", "--interface", "udp_multicast",
                                "--channel", GROUP, "--dbc", str(DBC), "--out", str(out)],
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=follower,
                               env={**udp_env, "COLUMNS": "200", "TERM": "xterm"}, cwd=REPO)
    os.close(follower)
    screen = b""
    try:
        started = time.monotonic() + 120
        while not out.exists() and process.poll() is None and time.monotonic() < started:
            time.sleep(0.05)
        assert out.exists(), f"daq record made no file (exit status {process.poll()})"
        send("faulty", 0, GROUP, udp_env)
        deadline = time.monotonic() + 30  # ends as soon as the table shows a value
        while b"EMS_EngSpeed=" not in screen and time.monotonic() < deadline:
            if select.select([leader], [], [], 0.2)[0]:
                screen += os.read(leader, 65536)
    finally:
        process.send_signal(signal.SIGINT)
        stopping = time.monotonic() + 60  # the recorder closes within seconds; a hang is a failure, not a wait
        while process.poll() is None and time.monotonic() < stopping:
            if select.select([leader], [], [], 0.2)[0]:
                try:
                    screen += os.read(leader, 65536)
                except OSError:
                    break
        try:
            process.wait(max(1.0, stopping - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(30)
            raise AssertionError("daq record did not stop within 60 s of Ctrl-C") from None
        finally:
            os.close(leader)
    text = screen.decode(errors="replace")
    assert "frames/s" in text and "EMS_EngSpeed=" in text and "0x555" in text
    assert "recorded 810 frames" in text and process.returncode == 130
