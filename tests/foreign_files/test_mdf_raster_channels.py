"""An ECU file's raster as CANape, INCA and dSPACE write it: channel arrays, invalid samples, channels without
numbers (coldphase/runfile/mdf_columns.py). The files are written here by asammdf in the ASAM layouts those tools
use; the values are known, so each test checks the reader against the truth, not against asammdf's reading."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from coldphase.runfile import read_run

N = 6
TIMES_S = np.arange(N) * 0.01


def _write(path: Path, signals: list) -> Path:
    from asammdf import MDF

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mdf = MDF(version="4.10")
        mdf.append(signals, acq_name="10ms")
        mdf.save(path, overwrite=True)
    return path


@pytest.fixture(scope="module")
def gain_map(tmp_path_factory) -> tuple[Path, np.ndarray]:
    """A 2 x 3 map measured row-oriented (the CA block's default layout), element [i][j] = 10 (i + 1) + j + 1,
    plus 100 per sample: as dSPACE's HIL example stores its Gain block's output."""
    from asammdf import Signal

    truth = np.array([[10 * (i + 1) + j + 1 for j in range(3)] for i in range(2)], np.int32)
    samples = truth[None] + 100 * np.arange(N, dtype=np.int32)[:, None, None]
    record = np.rec.fromarrays([samples], dtype=[("Gain", "<i4", (2, 3))])
    path = _write(tmp_path_factory.mktemp("ca") / "map.mf4",
                  [Signal(record, TIMES_S, name="Gain"), Signal(np.ones(N), TIMES_S, name="Other")])
    return path, samples


def test_a_map_that_is_not_square_reads_each_element_where_its_block_puts_it(gain_map):
    path, samples = gain_map
    batch = read_run(path).signals["10ms"]
    assert batch.names == [f"Gain[{i}][{j}]" for i in range(2) for j in range(3)] + ["Other"]  # once each, no "#2"
    for i in range(2):
        for j in range(3):
            np.testing.assert_array_equal(batch.column(f"Gain[{i}][{j}]"), samples[:, i, j])
    assert batch.column("Gain[1][0]")[:2].tolist() == [21, 121]  # asammdf's own Gain[1][0] channel reads 13, 113
    assert batch.exact["Gain[1][2]"].dtype == np.int32


@pytest.fixture(scope="module")
def invalid_file(tmp_path_factory) -> Path:
    from asammdf import Signal

    invalid = np.zeros(N, bool)
    invalid[2:4] = True  # a DAQ list that did not arrive: the record holds whatever was there
    return _write(tmp_path_factory.mktemp("inv") / "inca.mf4", [
        Signal(np.arange(N, dtype=np.int16) * 3, TIMES_S, name="IgnAngleAct", unit="deg", invalidation_bits=invalid),
        Signal(np.linspace(80.0, 90.0, N), TIMES_S, name="EMS_CoolantTemp", unit="degC"),
        Signal(np.array([b"ok"] * N), TIMES_S, name="Remark", encoding="latin-1")])


def test_samples_the_file_marks_invalid_are_absent_and_the_rest_kept(invalid_file):
    run = read_run(invalid_file)  # before: refused as a damaged file (asammdf dropped them, the columns' lengths
    batch = run.signals["10ms"]  # no longer matched the time stamps)
    ignition = batch.column("IgnAngleAct")
    assert np.isnan(ignition[2:4]).all()
    assert ignition[[0, 1, 4, 5]].tolist() == [0.0, 3.0, 12.0, 15.0]
    assert "IgnAngleAct" not in batch.exact  # an integer column cannot say "absent"
    np.testing.assert_allclose(batch.column("EMS_CoolantTemp"), np.linspace(80.0, 90.0, N))
    assert "raster 10ms: samples the file marks invalid (MDF invalidation bits) read as absent: IgnAngleAct 2 of 6" \
        in run.notes


def test_a_channel_without_numbers_is_named_not_dropped(invalid_file):
    notes = read_run(invalid_file).notes
    assert "raster 10ms: not read, no numbers a raster can use: Remark (texts)" in notes


def test_postproc_channels_counts_only_the_valid_samples(invalid_file):
    done = subprocess.run([sys.executable, "-m", "postproc.cli", "channels", str(invalid_file)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    head, bar = "\u2503", "\u2502"  # rich's table: the header's and the rows' column separators
    header = [cell.strip() for cell in next(line for line in lines if line.startswith(head)).split(head)]
    row = [cell.strip() for cell in next(line for line in lines if line.startswith(f"{bar} IgnAngleAct")).split(bar)]
    assert row[header.index("samples")] == "4"  # of 6


def test_two_groups_of_one_rate_are_two_rasters_and_export(tmp_path):
    """CANape names each group by its rate, so two measurement lists of 5000 ms are two groups called "5000 ms"
    (the ASAM set's Vector_MeasurementArrays.mf4 has ten). Before: read under two keys but one raster name, and
    ``daq export`` stacked both groups' columns into one table: a traceback."""
    from asammdf import MDF, Signal

    path = tmp_path / "canape.mf4"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mdf = MDF(version="4.10")
        mdf.append([Signal(np.arange(N, dtype=np.uint8), TIMES_S, name="A"),
                    Signal(np.arange(N, dtype=np.uint8) * 2, TIMES_S, name="B")], acq_name="5000 ms")
        mdf.append([Signal(np.arange(N, dtype=np.uint8) * 3, TIMES_S + 0.005, name="C")], acq_name="5000 ms")
        mdf.save(path)
    run = read_run(path)
    assert {key: (batch.raster, batch.names) for key, batch in run.signals.items()} == {
        "5000 ms": ("5000 ms", ["A", "B"]), "5000 ms#2": ("5000 ms#2", ["C"])}
    out = tmp_path / "canape.csv"
    done = subprocess.run([sys.executable, "-m", "daq.cli", "export", str(path), str(out), "--to", "csv"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    header = out.read_text().splitlines()[0]
    assert [cell.strip('"').split(" [")[0] for cell in header.split(",")][1:] == ["A", "B", "C"]
