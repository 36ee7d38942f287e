"""XCP options as a user gets them wrong (the command-line sweep), as real processes: one line, never a traceback."""

from __future__ import annotations

import pytest

from coldphase.errors import EXIT_DEVICE, EXIT_USAGE
from tests.helpers.paths import A2L
from tests.helpers.processes import daq


def test_an_unresolvable_xcp_host_is_one_line_without_pyxcps_traceback_at_exit():
    """pyxcp's Eth transport, half-built when the name does not resolve, printed an AttributeError's traceback
    from its destructor after the error line."""
    done = daq("calibrate", "--a2l", str(A2L), "--xcp", "udp", "--xcp-host", "no.such.host.invalid", "--get", "all")
    assert done.returncode == EXIT_DEVICE
    lines = done.stderr.splitlines()  # the resolver's own words follow (glibc: "Name or service not known")
    assert len(lines) == 1 and lines[0].startswith("daq: error: cannot resolve the XCP host 'no.such.host.invalid': ")


@pytest.mark.parametrize("limit", ["0", "-1"])
def test_an_a2l_find_limit_below_one_is_a_usage_error(limit: str):
    """0 said no variable matched; -1 listed all but the last."""
    done = daq("a2l", "find", "Ign", "--a2l", str(A2L), "--limit", limit)
    assert (done.returncode, done.stderr, done.stdout) == (EXIT_USAGE, "daq: error: --limit must be at least 1\n", "")
