"""The fault tests' bus: a udp_multicast group of their own, on a port of their own."""

from __future__ import annotations

import json
import os

from tests.helpers.net import free_udp_port

GROUP = "239.74.163.9"
BUS = ("--interface", "udp_multicast", "--channel", GROUP)


def bus_env() -> dict[str, str]:
    """python-can's CAN_CONFIG with a port of our own, for this process's children."""
    env = dict(os.environ)
    env["CAN_CONFIG"] = json.dumps({"port": free_udp_port()})
    return env
