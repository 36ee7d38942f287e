"""Shared by the fault tests: the recorder tests' process helpers and frame sets, a bus of our own."""

from __future__ import annotations

import json
import os
import socket
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "recorder"))

from rec_frames import as_batch, assert_same_frames, mixed  # noqa: E402,F401
from rec_proc import (DBC, daq, frames_on_disk, one_line_error, send, start_record, start_sender, stop,  # noqa: E402,F401
                      wait_for_frames)

GROUP = "239.74.163.9"
BUS = ("--interface", "udp_multicast", "--channel", GROUP)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("", 0))
        return probe.getsockname()[1]


def bus_env() -> dict[str, str]:
    """python-can's CAN_CONFIG with a port of our own, for this process's children."""
    env = dict(os.environ)
    env["CAN_CONFIG"] = json.dumps({"port": free_udp_port()})
    return env
