"""Shared by the recorder tests: a udp_multicast bus of their own, so parallel test runs never cross-talk."""

from __future__ import annotations

import json
import os

import pytest

from tests.helpers.net import free_udp_port


@pytest.fixture
def udp_port() -> int:
    return free_udp_port()


@pytest.fixture
def udp_env(udp_port: int, monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """python-can's CAN_CONFIG: the port for every bus opened here and in child processes."""
    monkeypatch.setenv("CAN_CONFIG", json.dumps({"port": udp_port}))
    return dict(os.environ)
