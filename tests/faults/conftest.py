"""The fault campaign's row collector: every fault test records the row it measured.

At the end of the session the rows are merged into ``out/faults.json`` (or
``$COLDPHASE_FAULTS_JSON``), from which ``tests/helpers/fault_table.py`` renders the table in docs/faults.md.
"""

from __future__ import annotations

import json

import pytest

from tests.helpers import fault_table as table

_ROWS: dict[str, dict] = {}


@pytest.fixture(scope="session")
def measured_rows() -> dict[str, dict]:
    return _ROWS


@pytest.fixture
def fault_row(request: pytest.FixtureRequest):
    """``fault_row(key, fault, trials, recovered, outcome)``: call it once the test's asserts have held."""
    def record(key: str, fault: str, trials: object, recovered: str, outcome: str) -> None:
        assert key in table.PRODUCERS, key
        test = request.node.nodeid.split("::")[0].replace("tests/faults/", "") + "::" + request.node.originalname
        _ROWS[key] = {"fault": fault, "trials": str(trials), "recovered": recovered, "outcome": outcome,
                      "test": "tests/faults/" + test.split("tests/faults/")[-1]}
    return record


def pytest_sessionfinish(session: pytest.Session) -> None:
    if not _ROWS:
        return
    merged = {k: v for k, v in {**table.load_measured(), **_ROWS}.items() if k in table.PRODUCERS}
    table.MEASURED.parent.mkdir(parents=True, exist_ok=True)
    table.MEASURED.write_text(json.dumps(merged, indent=1, sort_keys=True))
