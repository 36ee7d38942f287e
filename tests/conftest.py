"""Fixtures the analysis suites share (tests/postproc, tests/beyond).

Imports of the post-processor stay inside the fixtures: the SocketCAN suite's guest
collects below this folder too, and Python under QEMU TCG is slow to import pandas.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def analysis_of() -> Callable[..., object]:
    """``analysis_of(path, engine_path=None, **model_options)`` -> postproc Analysis, once per run and option set
    (the keywords are ``ModelOptions``' fields)."""
    from postproc.models.options import ModelOptions
    from postproc.pipeline.analyse import analyse

    cache: dict[tuple, object] = {}

    def get(path: Path, engine_path: Path | None = None, **options) -> object:
        key = (path, engine_path, tuple(sorted(options.items())))
        if key not in cache:
            cache[key] = analyse(path, engine_path, options=ModelOptions(**options))
        return cache[key]

    return get


@pytest.fixture(scope="session")
def truth_of() -> Callable[[Path], dict]:
    """The simulator's known answer beside a run (NAME.truth.json)."""
    from coldphase import testsheet

    return lambda path: json.loads(testsheet.truth_path(path).read_text())


@pytest.fixture
def free_udp_port() -> Callable[[], int]:
    """``free_udp_port()``: a UDP port no one holds now (``tests.helpers.net``), for XCP or a bus of a test's own."""
    from tests.helpers.net import free_udp_port

    return free_udp_port
