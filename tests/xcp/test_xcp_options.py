"""``daq record``'s XCP options -> XcpSource."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from tests.helpers.paths import A2L as SHIPPED_A2L

from coldphase.errors import BadInputError, DeviceError
from daq.experiment import MeasureRequest
from daq.sources.xcp.options import add_arguments, source_from_args


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(list(argv))


def test_no_xcp_no_source() -> None:
    assert source_from_args(parse()) is None


@pytest.mark.parametrize("argv, message", [
    (["--measure", "LambdaAct"], "need --xcp"),
    (["--xcp", "udp"], "needs --a2l"),
    (["--xcp", "udp", "--a2l", str(SHIPPED_A2L)], "nothing to measure"),
    (["--xcp", "udp", "--a2l", str(SHIPPED_A2L), "--measure", "LambdaAct", "--xcp-port", "0"], "out of range"),
    (["--xcp", "udp", "--a2l", str(SHIPPED_A2L), "--measure", "LambdaAct@2ms"], "no XCP event '2ms'"),
])
def test_bad_options_are_one_line(argv: list[str], message: str) -> None:
    with pytest.raises(BadInputError, match=message):
        source_from_args(parse(*argv))


def test_experiment_file_and_command_line_combine(tmp_path: Path) -> None:
    experiment = tmp_path / "exp.toml"
    experiment.write_text('[xcp]\ntransport = "tcp"\nhost = "127.0.0.2"\nport = 6000\n'
                          '[[measure]]\nname = "CatHeatActive"\n')
    source = source_from_args(parse("--a2l", str(SHIPPED_A2L), "--experiment", str(experiment),
                                    "--measure", "IgnAngleAct,IgnAngleMbt@10ms", "--xcp-port", "6001"))
    assert source.config.transport == "tcp" and source.endpoint == "TCP 127.0.0.2:6001"
    assert source.config.measures == [MeasureRequest("IgnAngleAct", "10ms"), MeasureRequest("IgnAngleMbt", "10ms"),
                                      MeasureRequest("CatHeatActive")]
    assert [(p.event.name, [m.name for m in p.measurements]) for p in source.plan] == [
        ("10ms", ["IgnAngleAct", "IgnAngleMbt"]), ("100ms", ["CatHeatActive"])]


def test_xcp_on_can_with_a_bus_that_cannot_open() -> None:
    source = source_from_args(parse("--a2l", str(SHIPPED_A2L), "--xcp", "can", "--measure", "LambdaAct"),
                              can_interface="no_such_interface", can_channel="x")
    with pytest.raises(DeviceError, match="cannot open CAN no_such_interface:x for XCP"):
        source.start(lambda item: None)
