"""A value-to-text channel of an MF4 that CANape or INCA wrote (gear "P", "R", "N", "D"; a temperature whose
code 255 reads "SNA") exported by the real ``daq export``: every format keeps its number and gives its text
beside it as ``NAME_text``, each sample's text the one asammdf reads from the source file."""

from __future__ import annotations

import csv
import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from asammdf import MDF
from mcap.reader import make_reader

from tests.foreign_files import own_mdf
from tests.helpers.processes import daq

TEXT_CHANNELS = ("GearPos", "OilTemp")


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> tuple[object, dict[str, list[str]]]:
    """The MF4 and its text channels' texts from its raw codes and conversion tables, read by asammdf."""
    path = own_mdf.write(tmp_path_factory.mktemp("texts") / "canape.mf4")
    with MDF(path) as mdf:
        gear, temp = (mdf.get(name, raw=True) for name in TEXT_CHANNELS)
        texts = {"GearPos": [v.decode() for v in gear.conversion.convert(gear.samples)],
                 "OilTemp": ["SNA" if code == own_mdf.NOT_AVAILABLE else str(float(number))
                             for code, number in zip(temp.samples, temp.conversion.convert(temp.samples))]}
    assert texts["GearPos"][:6] == ["P", "R", "N", "D", "unknown", "unknown"]
    assert texts["OilTemp"][:2] == ["SNA", "-39.5"]
    return path, texts


def _export(source_path, out, *args: str):
    done = daq("export", str(source_path), str(out), "--quiet", *args)
    assert done.returncode == 0, done.stderr
    return out


def test_csv_and_parquet_give_each_samples_text_beside_its_number(source, tmp_path):
    path, texts = source
    with _export(path, tmp_path / "t.csv", "--to", "csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    table = pq.read_table(_export(path, tmp_path / "t.parquet", "--to", "parquet"))
    for name in TEXT_CHANNELS:
        assert [row[f"{name}_text"] for row in rows] == texts[name]
        assert table.column(f"{name}_text").to_pylist() == texts[name]
    assert [int(row["GearPos"]) for row in rows][:6] == [0, 1, 2, 3, 4, 5]  # the code stays a number
    assert table.column_names.index("GearPos_text") == table.column_names.index("GearPos") + 1


def test_foxglove_gives_a_string_field_in_its_schema_and_every_message(source, tmp_path):
    path, texts = source
    out = _export(path, tmp_path / "t.mcap", "--to", "foxglove")
    with out.open("rb") as handle:
        messages = list(make_reader(handle).iter_messages(topics=["/ecu/10ms"]))
    schema = json.loads(messages[0][0].data)
    assert schema["properties"]["GearPos_text"]["type"] == "string"
    assert schema["properties"]["GearPos"]["type"] == "number"
    decoded = [json.loads(message.data) for _, _, message in messages]
    for name in TEXT_CHANNELS:
        assert [d[f"{name}_text"] for d in decoded] == texts[name]


@pytest.mark.parametrize("raster", [(), ("--raster", "10ms")], ids=["as-recorded", "raster"])
def test_mf4_gives_a_string_channel_asammdf_reads_back(source, tmp_path, raster):
    path, texts = source
    with MDF(_export(path, tmp_path / "t.mf4", "--to", "mf4", *raster)) as mdf:
        for name in TEXT_CHANNELS:
            assert [v.decode() for v in mdf.get(f"{name}_text").samples] == texts[name]
        assert np.array_equal(mdf.get("GearPos", raw=True).samples[:6], [0, 1, 2, 3, 4, 5])
