"""The A2Ls other XCPlite versions and builds wrote (tests/fixtures/xcplite_versions, MIT, LICENSE.XCPlite beside
them): V0.9.2, V1.0.0 and V6.4's C_Demo, and 917877c's hello_xcp built with a supplier's other options. Each is
read by ``daq a2l info/find`` and planned by the recorder as its live test records it; the calibration
segments read as each build declares them (one page, absolute addresses).

No slave runs here: tests/xcp/test_xcplite_versions_live.py does that when $COLDPHASE_XCPLITE_VERSIONS names a
folder of builds (benchmarks/xcplite_versions.sh builds them).
"""

from __future__ import annotations

import pytest

from daq.a2l.database import load_a2l
from daq.a2l.segments import declared_segments
from tests.helpers.paths import REPO
from tests.helpers.processes import daq

FIXTURES = REPO / "tests" / "fixtures" / "xcplite_versions"
# build -> (its events in A2L order, its transports as `daq a2l info` lists them, the counter, its event)
BUILDS = {
    "v092": (["mainloop", "calc_speed"], ["tcp  192.0.2.2:25611"], "loop_counter", "mainloop"),
    "v100": (["mainloop", "calc_power", "async"], ["tcp  192.0.2.2:25612"], "counter", "mainloop"),
    "v204_us": (["calc_power", "mainloop"], ["none (give --xcp-host and --xcp-port)"], "counter", "mainloop"),
    "v204_mtu": (["calc_power", "mainloop"], ["none (give --xcp-host and --xcp-port)"], "counter", "mainloop"),
    "v204_calabs": (["calc_power", "mainloop"], ["none (give --xcp-host and --xcp-port)"], "counter", "mainloop"),
    "v204_1page": (["calc_power", "mainloop"], ["none (give --xcp-host and --xcp-port)"], "counter", "mainloop"),
    "v64_c_demo": (["ecuTask"], ["udp  127.0.0.1:25618"], "wordCounter", "ecuTask"),
}


def _section(text: str, start: str, end: str | None) -> list[str]:
    part = text.split(start)[1]
    part = part.split(end)[0] if end else part
    return [line.strip() for line in part.splitlines() if line.strip()]


@pytest.mark.parametrize("build", sorted(BUILDS))
def test_a2l_info_lists_each_builds_events_and_transports(build: str) -> None:
    events, transports, _, _ = BUILDS[build]
    done = daq("a2l", "info", str(FIXTURES / f"{build}.a2l"))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert [line.split()[1] for line in _section(done.stdout, "XCP events:", "XCP transports:")] == events
    assert _section(done.stdout, "XCP transports:", None) == transports


@pytest.mark.parametrize("build", sorted(BUILDS))
def test_the_counter_is_planned_on_its_event(build: str) -> None:
    """What the live test records: the build's counter, on the event its A2L fixes it to."""
    from daq.experiment import MeasureRequest
    from daq.sources.xcp.plan import plan_lists

    _, _, counter, event = BUILDS[build]
    (planned,) = plan_lists(load_a2l(FIXTURES / f"{build}.a2l"), [MeasureRequest(counter)])
    assert planned.event.name == event and [m.name for m in planned.measurements] == [counter]
    found = daq("a2l", "find", counter, "--a2l", str(FIXTURES / f"{build}.a2l"))
    assert found.returncode == 0 and event in found.stdout.splitlines()[1], found.stdout


def test_v64_c_demo_event_has_its_2_ms_cycle() -> None:
    (event,) = load_a2l(FIXTURES / "v64_c_demo.a2l").events
    assert (event.name, event.cycle_ns) == ("ecuTask", 2_000_000)


def test_single_page_segments_are_on_their_one_page() -> None:
    """OPTION_CAL_SEGMENTS_SINGLE_PAGE: each segment declares page 0 only; such a slave answers no GET_CAL_PAGE."""
    segments = declared_segments(load_a2l(FIXTURES / "v204_1page.a2l"))
    assert [(s.name, s.single_page, s.page("working"), s.page("reference")) for s in segments] == [
        ("epk", 0, 0, None), ("params", 0, 0, None)]
    two = declared_segments(load_a2l(FIXTURES / "v204_us.a2l"))
    assert [s.single_page for s in two] == [None, None]


def test_absolute_calibration_segments_hold_their_parameters() -> None:
    """OPTION_CAL_SEGMENTS_ABS: parameters at absolute addresses (extension 0) inside their MEMORY_SEGMENT."""
    a2l = load_a2l(FIXTURES / "v204_calabs.a2l")
    done = daq("a2l", "find", "params.*", "--a2l", str(FIXTURES / "v204_calabs.a2l"))
    assert done.returncode == 0, done.stderr
    rows = {line.split()[0]: line for line in done.stdout.splitlines()[1:]}
    assert "132F4" in rows["params.counter_max"].upper(), rows
    (params,) = [s for s in declared_segments(a2l) if s.name == "params"]
    assert (params.address, params.size) == (0x132F0, 12) and params.contains(0x132F4, 2)
