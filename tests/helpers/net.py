"""Buses and ports of a test's own, so tests running at once never cross-talk."""

from __future__ import annotations

import itertools
import os
import random
import socket

GROUP = "239.74.163.2"  # the recorder tests' udp_multicast group

# Ports are handed out below Linux's ephemeral range (32768-60999): a port the kernel can
# give any client socket (pyxcp's, a resolver's) may be taken between the probe and the
# recorder's bind, which failed CI once with "Address already in use". Each xdist worker
# walks its own block, so two tests of one session never get the same port.
_FIRST_PORT, _BLOCK = 20000, 1500
_WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0) % 8
_START = _FIRST_PORT + _WORKER * _BLOCK
_NEXT = itertools.count(random.Random(os.getpid()).randrange(_BLOCK))


def _is_free(port: int) -> bool:
    for kind in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
        with socket.socket(socket.AF_INET, kind) as probe:
            try:
                probe.bind(("", port))
            except OSError:
                return False
    return True


def free_udp_port() -> int:
    """A port no one on this host holds, for UDP or TCP: python-can's udp_multicast bus is
    group + port, and every receiver bound to the port sees every group's datagrams."""
    for _ in range(_BLOCK):
        port = _START + next(_NEXT) % _BLOCK
        if _is_free(port):
            return port
    raise RuntimeError(f"no free port in {_START}..{_START + _BLOCK - 1}")
