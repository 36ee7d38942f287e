"""The fault table in docs/faults.md is what this session's fault tests measured (runs last in tests/faults)."""

from __future__ import annotations

import pytest

from tests.helpers import fault_table


def test_readme_table_matches_what_the_tests_measured(measured_rows):
    missing = [key for key in fault_table.PRODUCERS if key not in measured_rows]
    if missing:
        pytest.skip(f"not every fault test ran in this session (missing {', '.join(missing)})")
    want = fault_table.render(measured_rows)
    got = fault_table.readme_table()
    assert got == want, "docs/faults.md is stale: run python -m pytest tests/faults, then " \
                        "python -m tests.helpers.fault_table and paste its output into docs/faults.md\n" + want
