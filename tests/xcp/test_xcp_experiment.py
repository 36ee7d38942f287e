"""--measure options and measurement files."""

from __future__ import annotations

from pathlib import Path

import pytest

from coldphase.errors import BadInputError
from daq.experiment import MeasureRequest, load_experiment, parse_measure_option


def test_measure_option() -> None:
    assert parse_measure_option("IgnAngleAct, IgnAngleMbt@10ms") == [
        MeasureRequest("IgnAngleAct", "10ms"), MeasureRequest("IgnAngleMbt", "10ms")]
    assert parse_measure_option("CatHeatActive") == [MeasureRequest("CatHeatActive", None)]
    for bad in ("", "@10ms", "A@", " , "):
        with pytest.raises(BadInputError):
            parse_measure_option(bad)


def test_measurement_file(tmp_path: Path) -> None:
    path = tmp_path / "exp.toml"
    path.write_text('[xcp]\ntransport = "tcp"\nport = 5556\nseed_key = "SeedNKeyXcp.dll"\n\n'
                    '[[measure]]\nnames = ["IgnAngleAct", "LambdaAct"]\nraster = "10ms"\n\n'
                    '[[measure]]\nname = "CatHeatActive"\n')
    experiment = load_experiment(path)
    assert experiment.measures == [MeasureRequest("IgnAngleAct", "10ms"), MeasureRequest("LambdaAct", "10ms"),
                                   MeasureRequest("CatHeatActive", None)]
    assert experiment.xcp == {"transport": "tcp", "port": 5556, "seed_key": "SeedNKeyXcp.dll"}


@pytest.mark.parametrize("text, message", [
    ("[[measure]\n", "not valid TOML"),
    ("title = 1\n", "no \\[\\[measure\\]\\]"),
    ("[[measure]]\nraster = '10ms'\n", "needs name"),
    ("[[measure]]\nname = 'A'\nraster = 10\n", "raster must be a string"),
    ("[xcp]\ntransport = 'usb'\n[[measure]]\nname = 'A'\n", "transport must be one of"),
    ("[xcp]\nport = 70000\n[[measure]]\nname = 'A'\n", "port must be"),
    ("[xcp]\nspeed = 1\n[[measure]]\nname = 'A'\n", "unknown \\[xcp\\] keys: speed"),
    ("[xcp]\nseed_key = 1\n[[measure]]\nname = 'A'\n", "seed_key must be a library's path or module:function"),
])
def test_bad_measurement_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "exp.toml"
    path.write_text(text)
    with pytest.raises(BadInputError, match=message):
        load_experiment(path)


def test_unreadable_measurement_file(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="cannot read measurement file"):
        load_experiment(tmp_path / "none.toml")
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(BadInputError, match="not a text file"):
        load_experiment(binary)
