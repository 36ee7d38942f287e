"""``--dbc [CH:]FILE`` (coldphase/dbcs.py) on the real CLI: a car's own database, per bus channel, in the
formats cantools reads; exports that never decode bytes a frame did not have; refusals that name the frames.

Real cars' logs are in ``../shared/data/foreign`` (or ``$COLDPHASE_SHARED/data/foreign``); the tests on them are
skipped with the reason without it. The rest write small logs with python-can's own writers.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import can
import cantools
import numpy as np
import pytest
from asammdf import MDF

from tests.helpers.canlogs import write_log
from tests.helpers.paths import DBC, REPO, SHARED

FOREIGN = SHARED / "data" / "foreign"
KONA, HYUNDAI = Path("cars/kona_runlog.trc"), Path("dbc/hyundai_2015_ccan.dbc")
needs_foreign = pytest.mark.skipif(not (FOREIGN / KONA).is_file() or not (FOREIGN / HYUNDAI).is_file(),
                                   reason=f"needs the real cars' logs in {FOREIGN} (or set COLDPHASE_SHARED)")
VEHICLE = cantools.database.load_file(str(DBC))
BODY_DBC = """VERSION ""
BU_: BODY
BO_ 416 BODY_1: 4 BODY
 SG_ BodyValue : 0|16@1+ (1,0) [0|65535] "" BODY
"""


def cli(tool: str, *args: str | Path, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"{tool}.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd, env={**os.environ, "PYTHONPATH": str(REPO)})


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _speed_frames(n: int, channel: int, t0: float = 1.0) -> list[can.Message]:
    esp = VEHICLE.get_message_by_name("ESP_1")
    return [can.Message(timestamp=t0 + 0.02 * k, arbitration_id=esp.frame_id, channel=channel, is_extended_id=False,
                        data=esp.encode({"ESP_VehicleSpeed": 0.5 * (k % 1000), "ESP_BrakePressed": 0}))
            for k in range(n)]


def _short_ems2(n: int) -> list[can.Message]:
    """0x0D0 EMS_2 sent with 6 bytes where the DBC says 8 (a Passat's 0x0D0 is so): its checksum byte is missing."""
    return [can.Message(timestamp=1.01 + 0.02 * k, arbitration_id=0x0D0, is_extended_id=False, channel=0,
                        data=bytes([k & 0xFF, 0, 0x10, 0, 0, 0])) for k in range(n)]


@pytest.fixture(scope="module")
def mixed_log(tmp_path_factory) -> Path:
    """An ASC log: 50 ESP_1 frames, 40 EMS_2 frames of 6 bytes, in time order."""
    frames = sorted(_speed_frames(50, 0) + _short_ems2(40), key=lambda m: m.timestamp)
    return write_log(frames, tmp_path_factory.mktemp("dbc") / "short.asc")


@needs_foreign
def test_the_kona_trace_exports_its_signals_with_its_own_dbc(tmp_path):
    """The Done-when command: every frame of the DBC's ids exported; a wheel speed equals cantools' own decode."""
    out = tmp_path / "k.csv"
    done = cli("daq", "export", KONA, out, "--to", "csv", "--dbc", HYUNDAI, cwd=FOREIGN)
    assert done.returncode == 0, done.stderr
    database = cantools.database.load_file(str(FOREIGN / HYUNDAI), strict=False)
    frames = list(can.TRCReader(str(FOREIGN / KONA)))
    ours = [m for m in frames if m.arbitration_id in {x.frame_id for x in database.messages}]
    rows = _rows(out)
    assert len(rows) == len({round(m.timestamp - frames[0].timestamp, 6) for m in ours}) > len(frames) / 2
    wheel = database.get_message_by_name("WHL_SPD11")
    expected = [wheel.decode(m.data, decode_choices=False)["WHL_SPD_FL"]
                for m in ours if m.arbitration_id == wheel.frame_id]
    got = [float(r["WHL_SPD_FL [km/h]"]) for r in rows if r["WHL_SPD_FL [km/h]"] != ""]
    assert len(expected) > 100 and np.allclose(got[:len(expected)], expected)
    without = cli("daq", "export", KONA, tmp_path / "k0.csv", "--to", "csv", cwd=FOREIGN)
    assert without.returncode == 0 and len(_rows(tmp_path / "k0.csv")) < len(rows) / 5  # the shipped DBC: a few ids


@needs_foreign
def test_postproc_channels_with_the_kona_map_says_which_contract_names_resolve():
    map_path = REPO / "docs" / "channels" / "kona.toml"
    done = cli("postproc", "channels", KONA, "--dbc", HYUNDAI, "--channels", map_path, "--json", cwd=FOREIGN)
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    resolved = {r["contract"]: (r["channel"], r["samples"]) for r in found["channels"] if r["contract"]}
    assert resolved["ESP_VehicleSpeed"][0] == "WHL_SPD_FL" and resolved["ESP_VehicleSpeed"][1] > 100
    assert resolved["EMS_CoolantTemp"][0] == "TEMP_ENG" and resolved["EMS_CoolantTemp"][1] > 100
    assert "ESP_VehicleSpeed" not in found["missing"] and not found["map_unmatched"]
    assert found["frames"]["total"] == len(list(can.TRCReader(str(FOREIGN / KONA))))
    assert "--dbc" in found["frames"]["databases"]


@needs_foreign
def test_a_log_of_no_dbc_message_is_refused_with_its_frames_and_ids(tmp_path):
    """Not "no samples between --start None and --end None": how many frames, which ids, and what to do."""
    log = FOREIGN / "cars" / "evox_ERROR.trc"
    frames = [m for m in can.TRCReader(str(log)) if not m.is_error_frame and not m.is_remote_frame]
    done = cli("daq", "export", log, tmp_path / "e.csv", "--to", "csv")
    assert done.returncode == 5 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    first = max({m.arbitration_id for m in frames}, key=[m.arbitration_id for m in frames].count)
    assert f"none of its {len(frames)} CAN frames" in done.stderr and f"0x{first:X}" in done.stderr
    assert "None" not in done.stderr and "--dbc" in done.stderr and not (tmp_path / "e.csv").exists()
    report = cli("postproc", "report", log, "--out", tmp_path / "r", "--quiet")
    assert report.returncode == 5 and f"{len(frames)} CAN frames" in report.stderr, report.stderr


def test_a_short_frame_is_never_decoded_from_invented_bytes(mixed_log, tmp_path):
    """EMS_2 with 6 of its 8 bytes: no EMS_2 column, a note with the count; ESP_1's 50 frames all exported."""
    out = tmp_path / "short.csv"
    done = cli("daq", "export", mixed_log, out, "--to", "csv")
    assert done.returncode == 0, done.stderr
    rows = _rows(out)
    assert "EMS_ManifoldPress [kPa]" not in rows[0] and len(rows) == 50
    assert [float(r["ESP_VehicleSpeed [km/h]"]) for r in rows] == [0.5 * k for k in range(50)]
    assert "0xD0 EMS_2: 40 with 6 bytes; its signals need 8" in done.stderr
    asked = cli("daq", "export", mixed_log, tmp_path / "m.csv", "--to", "csv", "--signals", "EMS_ManifoldPress")
    assert asked.returncode == 5 and "EMS_ManifoldPress is a signal of EMS_2 (0xD0)" in asked.stderr, asked.stderr
    assert "40 with 6 bytes" in asked.stderr
    listed = cli("postproc", "channels", mixed_log)
    assert listed.returncode == 0, listed.stderr
    assert "0xD0 EMS_2: 40 frames, 0 samples: 40 with 6 bytes (the DBC says 8)" in listed.stdout
    assert "90 CAN frames (channel 0: 90)" in listed.stdout
    assert "note: no DBC embedded in the run file" in listed.stdout


@pytest.mark.parametrize("suffix", [".kcd", ".sym"])
def test_kcd_and_sym_databases_decode_as_the_dbc_does(mixed_log, tmp_path, suffix):
    database = tmp_path / f"vehicle{suffix}"
    cantools.database.dump_file(VEHICLE, str(database))
    out = tmp_path / "other.csv"
    done = cli("daq", "export", mixed_log, out, "--to", "csv", "--dbc", database)
    assert done.returncode == 0, done.stderr
    assert [float(r["ESP_VehicleSpeed [km/h]"]) for r in _rows(out)] == [0.5 * k for k in range(50)]


def test_a_database_per_bus_channel(tmp_path):
    """Channel 0 with the project's DBC, channel 1 with its own: the same id is two messages."""
    (tmp_path / "body.dbc").write_text(BODY_DBC)
    frames = sorted(_speed_frames(30, 0) + _speed_frames(20, 1, t0=1.005), key=lambda m: m.timestamp)
    log = write_log(frames, tmp_path / "two.blf")
    out = tmp_path / "two.csv"
    done = cli("daq", "export", log, out, "--to", "csv", "--dbc", f"1:{tmp_path / 'body.dbc'}")
    assert done.returncode == 0, done.stderr
    rows = _rows(out)
    speeds = [float(r["ESP_VehicleSpeed [km/h]"]) for r in rows if r["ESP_VehicleSpeed [km/h]"] != ""]
    body = [int(float(r["BodyValue"])) for r in rows if r["BodyValue"] != ""]
    assert len(rows) == 50 and list(dict.fromkeys(speeds)) == [0.5 * k for k in range(30)]  # held between frames
    assert list(dict.fromkeys(body)) == [50 * k for k in range(20)]  # 0.5 * k km/h / 0.01: the body DBC's reading
    assert "channels other than 1 decoded with the project's dbc/vehicle.dbc" in done.stderr


def test_bad_databases_and_windows_are_one_line_without_none(mixed_log, tmp_path):
    (tmp_path / "junk.dbc").write_text("this is not a database\n")
    for database, code, why in ((tmp_path / "missing.dbc", 3, "no such file"), (tmp_path / "junk.dbc", 3, "not a CAN"),
                                (f"999:{DBC}", 2, "a bus channel is 0..255")):
        done = cli("daq", "export", mixed_log, tmp_path / "x.csv", "--to", "csv", "--dbc", database)
        assert done.returncode == code and why in done.stderr.strip().splitlines()[-1], done.stderr
        assert "Traceback" not in done.stderr and (code == 2 or len(done.stderr.strip().splitlines()) == 1)
    late = cli("daq", "export", mixed_log, tmp_path / "x.csv", "--to", "csv", "--start", "500")
    assert late.returncode == 5 and "no samples after --start 500 s" in late.stderr and "None" not in late.stderr
    listed = cli("postproc", "channels", mixed_log, "--dbc", tmp_path / "junk.dbc")
    assert listed.returncode == 3 and "not a CAN database" in listed.stderr, listed.stderr


def test_postproc_channels_shows_the_readers_notes(tmp_path):
    """A BLF cut short: whatever the reader notes about it is printed before the table."""
    from coldphase.runfile import read_run

    whole = write_log(_speed_frames(3000, 0), tmp_path / "whole.blf")
    cut = tmp_path / "cut.blf"
    cut.write_bytes(whole.read_bytes()[:whole.stat().st_size * 2 // 3])
    run = read_run(cut)
    listed = cli("postproc", "channels", cut)
    assert listed.returncode == 0, listed.stderr
    assert run.notes and all(f"note: {note}" in listed.stdout for note in run.notes)
    assert f"{len(run.frames)} CAN frames (channel 0: {len(run.frames)})" in listed.stdout


def test_batch_and_report_read_with_the_given_database(tmp_path):
    """The --dbc reaches batch's worker processes: the run's error names the database its frames were read with."""
    (tmp_path / "body.dbc").write_text(BODY_DBC)
    log = write_log(_speed_frames(50, 0), tmp_path / "speed.asc", "[bags]\nphase1_fuel_g = 300\nphase3_fuel_g = 280\n")
    database = tmp_path / "body.dbc"
    report = cli("postproc", "report", log, "--out", tmp_path / "r", "--quiet", "--dbc", database)
    assert report.returncode == 5, report.stderr
    assert f"50 of its 50 CAN frames are messages of --dbc {database}" in report.stderr
    batch = cli("postproc", "batch", log, "--out", tmp_path / "b", "--workers", "1", "--quiet", "--dbc", database)
    assert batch.returncode == 5, batch.stderr
    kept = json.loads((tmp_path / "b" / "batch.json").read_text())["options"]
    assert kept["dbc"] == [str(database)]
    import pyarrow.parquet as pq
    errors = pq.read_table(tmp_path / "b" / "fleet.parquet").column("error").to_pylist()
    assert len(errors) == 1 and f"messages of --dbc {database}" in errors[0]


def test_a_projects_run_decodes_with_the_users_database_instead_of_its_own(us06_run, tmp_path):
    """The run's embedded DBC is the default; --dbc (here the same contract as KCD) wins, and a note says so."""
    kcd = tmp_path / "vehicle.kcd"
    cantools.database.dump_file(VEHICLE, str(kcd))
    own, theirs = tmp_path / "own.csv", tmp_path / "kcd.csv"
    args = ("--to", "csv", "--signals", "EMS_EngSpeed,ESP_VehicleSpeed", "--raster", "1s")
    first = cli("daq", "export", us06_run, own, *args)
    second = cli("daq", "export", us06_run, theirs, *args, "--dbc", kcd)
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert "note" not in first.stderr
    assert f"decoded with --dbc {kcd}, not the run's embedded DBC" in second.stderr
    assert own.read_text() == theirs.read_text() and len(_rows(own)) > 500


@pytest.mark.parametrize("option, attached", [("body.dbc", {"body.dbc"}), ("1:body.dbc", {"vehicle.dbc",
                                                                                         "ch1-body.dbc"})])
def test_an_export_attaches_the_databases_it_decoded_with(us06_run, tmp_path, option, attached):
    """--dbc for every channel replaces the run's own DBC among the attachments; for one channel it joins it."""
    from mcap.reader import make_reader

    (tmp_path / "body.dbc").write_text(BODY_DBC)
    out = tmp_path / "fox.mcap"
    done = cli("daq", "export", us06_run, out, "--to", "foxglove", "--signals", "IgnAngleAct", "--dbc", option,
               "--end", "5", cwd=tmp_path)
    mf4 = tmp_path / "out.mf4"
    again = cli("daq", "export", us06_run, mf4, "--to", "mf4", "--signals", "IgnAngleAct", "--dbc", option,
                "--end", "5", cwd=tmp_path)
    assert done.returncode == 0 and again.returncode == 0, done.stderr + again.stderr
    with out.open("rb") as handle:
        found = {a.name: a for a in make_reader(handle).iter_attachments() if a.name.endswith(".dbc")}
    assert set(found) == attached
    assert found["ch1-body.dbc" if option.startswith("1:") else "body.dbc"].data == BODY_DBC.encode()
    assert {a.media_type for a in found.values()} == {"application/x-dbc"}
    with MDF(mf4) as mdf:
        names = {mdf.extract_attachment(k)[1].name for k in range(len(mdf.attachments))}
    assert {n for n in names if n.endswith(".dbc")} == attached
