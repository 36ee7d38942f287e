"""Buses and ports of a test's own, so tests running at once never cross-talk."""

from __future__ import annotations

import socket

GROUP = "239.74.163.2"  # the recorder tests' udp_multicast group


def free_udp_port() -> int:
    """A port no one on this host listens on: python-can's udp_multicast bus is group + port,
    and every receiver bound to the port sees every group's datagrams unless it opts out."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("", 0))
        return probe.getsockname()[1]
