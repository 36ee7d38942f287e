"""Our .mf4 is ASAM bus logging that other tools decode, and we read theirs.

asammdf's ``extract_bus_logging`` (what CANape-style tools do with a DBC) must decode
vehicle.dbc signals from our file to the values cantools encoded; python-can's MF4Reader
must read our frames; our reader must read python-can's MF4Writer output.
"""

from __future__ import annotations

from pathlib import Path

import can
import cantools
import numpy as np
import pytest
from asammdf import MDF
from tests.helpers.runfile_synth import T0_NS, assert_frames_equal, frames

from coldphase.runfile import open_writer, read_run
from coldphase.records import FLAG_BRS, FLAG_ERROR, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FLAG_RX, FrameBatch

DBC = Path(__file__).resolve().parents[2] / "dbc" / "vehicle.dbc"


def _encoded_frames(n: int) -> tuple[FrameBatch, dict[str, np.ndarray]]:
    """n frames each of EMS_1, ESP_1 and EMS_Temp on a 10 ms grid, with known signal values."""
    db = cantools.database.load_file(DBC)
    rng = np.random.default_rng(7)
    values = {
        "EMS_EngSpeed": np.round(rng.uniform(600, 6000, n) / 0.25) * 0.25,
        "EMS_PedalPos": np.round(rng.uniform(0, 100, n) / 0.4) * 0.4,
        "ESP_VehicleSpeed": np.round(rng.uniform(0, 130, n) / 0.01) * 0.01,
        "EMS_CoolantTemp": np.round(rng.uniform(-7, 95, n) / 0.1) * 0.1,
    }
    rows = []
    for i in range(n):
        rows.append((0x0C0, db.encode_message("EMS_1", {
            "EMS_EngSpeed": values["EMS_EngSpeed"][i], "EMS_EngTorqueAct": 50,
            "EMS_PedalPos": values["EMS_PedalPos"][i],
            "EMS_EngRunning": 1, "EMS_IdleActive": 0, "EMS_FuelCutoff": 0, "EMS_1_Counter": i % 16,
            "EMS_1_Checksum": 0})))
        rows.append((0x1A0, db.encode_message("ESP_1", {
            "ESP_VehicleSpeed": values["ESP_VehicleSpeed"][i], "ESP_BrakePressed": 0})))
        rows.append((0x3C0, db.encode_message("EMS_Temp", {
            "EMS_CoolantTemp": values["EMS_CoolantTemp"][i], "EMS_IntakeAirTemp": 20, "EMS_AmbientTemp": -7,
            "EMS_BatteryVoltage": 13.8, "EMS_AlternatorCurrent": 20})))
    k = len(rows)
    data = np.frombuffer(b"".join(payload for _, payload in rows), np.uint8).reshape(k, 8).copy()
    stamps = T0_NS + (np.arange(k) // 3) * 10_000_000 + (np.arange(k) % 3) * 100_000
    batch = FrameBatch(stamps.astype(np.int64), np.zeros(k, np.uint8), np.array([r[0] for r in rows], np.uint32),
                       np.full(k, FLAG_RX, np.uint8), np.full(k, 8, np.uint8), data)
    return batch, values


def test_asammdf_extract_bus_logging_decodes_our_mf4(tmp_path: Path) -> None:
    batch, values = _encoded_frames(400)
    path = tmp_path / "bus.mf4"
    with open_writer(path, dbc=DBC) as writer:
        writer.write_frames(batch)
    with MDF(path) as mdf:
        decoded = mdf.extract_bus_logging({"CAN": [(DBC, 0)]})
        for name, want in values.items():
            signal = decoded.get(name)
            np.testing.assert_allclose(signal.samples, want, atol=1e-9, err_msg=name)
            assert len(signal.timestamps) == 400
        speed = decoded.get("EMS_EngSpeed")
        np.testing.assert_allclose(speed.timestamps, np.arange(400) * 0.010, atol=1e-9)
        assert mdf.header.start_time.timestamp() == pytest.approx(T0_NS / 1e9, abs=1e-6)


def test_python_can_reads_our_mf4(tmp_path: Path) -> None:
    batch = frames(2_000, seed=8)
    path = tmp_path / "ours.mf4"
    with open_writer(path) as writer:
        writer.write_frames(batch)
    messages = sorted(can.io.MF4Reader(str(path)), key=lambda m: m.timestamp)
    assert len(messages) == 2_000
    for i in np.flatnonzero(batch.flags & (FLAG_FD | FLAG_REMOTE | FLAG_ERROR) == 0)[:300]:
        msg = messages[i]
        assert msg.arbitration_id == batch.arbitration_id[i]
        assert msg.is_extended_id == bool(batch.flags[i] & FLAG_EXTENDED)
        assert bytes(msg.data) == batch.data[i, :batch.lengths()[i]].tobytes()
        assert msg.timestamp == pytest.approx(batch.timestamp_ns[i] / 1e9, abs=2e-6)
    fd = np.flatnonzero(batch.flags & FLAG_FD & ~np.uint8(FLAG_ERROR))
    assert all(messages[i].is_fd and len(messages[i].data) == batch.lengths()[i] for i in fd)
    assert sum(m.is_error_frame for m in messages) == int(np.count_nonzero(batch.flags & FLAG_ERROR))


def test_we_read_python_can_mf4writer_output(tmp_path: Path) -> None:
    """python-can writes ASAM bus logging as CANape and INCA do: data, error, remote groups."""
    path = tmp_path / "theirs.mf4"
    sent = [
        can.Message(timestamp=1_760_000_000.001, arbitration_id=0x0C0, data=bytes(range(8)), channel=0,
                    is_extended_id=False),
        can.Message(timestamp=1_760_000_000.002, arbitration_id=0x1ABCDEF, is_extended_id=True, data=b"\x01\x02",
                    channel=1),
        can.Message(timestamp=1_760_000_000.003, arbitration_id=0x123, is_fd=True, bitrate_switch=True,
                    data=bytes(range(64)), channel=0, is_extended_id=False),
        can.Message(timestamp=1_760_000_000.004, arbitration_id=0x2B0, is_remote_frame=True, dlc=4, channel=0,
                    is_extended_id=False),
        can.Message(timestamp=1_760_000_000.005, is_error_frame=True, channel=0, is_extended_id=False),
        can.Message(timestamp=1_760_000_000.006, arbitration_id=0x3C0, data=b"\xAA" * 8, channel=0, is_rx=False,
                    is_extended_id=False),
    ]
    writer = can.io.MF4Writer(str(path))
    for msg in sent:
        writer.on_message_received(msg)
    writer.stop()

    got = read_run(path).frames

    assert len(got) == 6
    np.testing.assert_array_equal(got.arbitration_id, [0x0C0, 0x1ABCDEF, 0x123, 0x2B0, 0, 0x3C0])
    np.testing.assert_array_equal(got.channel, [0, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(got.flags, [
        FLAG_RX, FLAG_RX | FLAG_EXTENDED, FLAG_RX | FLAG_FD | FLAG_BRS, FLAG_RX | FLAG_REMOTE,
        FLAG_RX | FLAG_ERROR, 0])
    np.testing.assert_array_equal(got.dlc, [8, 2, 15, 4, 0, 8])
    assert got.data.shape == (6, 64)
    assert got.data[0, :8].tobytes() == bytes(range(8)) and got.data[2].tobytes() == bytes(range(64))
    assert not got.data[3:5].any()
    # python-can stores times relative to a float start: microsecond-exact, not nanosecond.
    np.testing.assert_allclose((got.timestamp_ns - got.timestamp_ns[0]) / 1e6, [0, 1, 2, 3, 4, 5], atol=1e-3)
    assert abs(int(got.timestamp_ns[0]) - 1_760_000_000_001_000_000) < 2_000


def test_mf4_round_trip_of_every_frame_kind_keeps_time_order(tmp_path: Path) -> None:
    """Data, error and remote frames live in three MDF groups; they merge back in time order."""
    batch = frames(20_000, seed=9)
    path = tmp_path / "kinds.mf4"
    with open_writer(path) as writer:
        writer.write_frames(batch)
    with MDF(path) as mdf:
        names = [g.channels[1].name for g in mdf.groups]
    assert names[:3] == ["CAN_DataFrame", "CAN_ErrorFrame", "CAN_RemoteFrame"]
    assert_frames_equal(read_run(path).frames, batch)


def test_records_the_file_marks_invalid_are_no_frames_as_python_can_reads_it(tmp_path: Path) -> None:
    """A bus-logging structure with invalidation bits (the ASAM layout allows them): before, asammdf dropped
    those records from the structure but not from the time stamps, and the file was refused as damaged."""
    from asammdf import Signal
    from asammdf.blocks.v4_blocks import SourceInformation
    from asammdf.blocks.v4_constants import BUS_TYPE_CAN, FLAG_CG_BUS_EVENT, SOURCE_BUS

    from coldphase.runfile.mf4_format import BUS_GROUPS

    n = 10
    records = np.zeros(n, [(f"CAN_DataFrame.{name}", kind) for name, kind in BUS_GROUPS["CAN_DataFrame"][1]])
    records["CAN_DataFrame.ID"] = 0x100 + np.arange(n)
    records["CAN_DataFrame.DLC"] = records["CAN_DataFrame.DataLength"] = 8
    records["CAN_DataFrame.DataBytes"][:, 0] = np.arange(n)
    invalid = np.zeros(n, bool)
    invalid[[4, 7]] = True
    mdf = MDF(version="4.10")
    mdf.append(Signal(records, np.arange(n) * 0.01, name="CAN_DataFrame", invalidation_bits=invalid,
                      source=SourceInformation(source_type=SOURCE_BUS, bus_type=BUS_TYPE_CAN)))
    mdf.groups[0].channel_group.flags |= FLAG_CG_BUS_EVENT
    path = tmp_path / "logger.mf4"
    mdf.save(path)

    run = read_run(path)
    theirs = list(can.io.MF4Reader(str(path)))

    assert run.frames.arbitration_id.tolist() == [m.arbitration_id for m in theirs] == [
        0x100 + i for i in range(n) if not invalid[i]]
    assert run.frames.data[:, 0].tolist() == [m.data[0] for m in theirs]
    assert run.notes == ["CAN_DataFrame: 2 of 10 records the file marks invalid (MDF invalidation bits) are not "
                         "read as frames"]


def test_signals_a_tool_decoded_from_the_bus_are_read_as_rasters(tmp_path: Path) -> None:
    """asammdf's extract_bus_logging (what a CANape-style tool sends as "the decoded log") keeps the bus-event flag
    on its groups of decoded signals. Before, they were taken for another bus's logging ("group 0 logs another
    bus (EMS_EngSpeed)") and the file held "no CAN frames and no ECU samples"."""
    batch, values = _encoded_frames(400)
    path = tmp_path / "bus.mf4"
    with open_writer(path, dbc=DBC) as writer:
        writer.write_frames(batch)
    with MDF(path) as mdf:
        mdf.extract_bus_logging({"CAN": [(DBC, 0)]}).save(tmp_path / "decoded.mf4")

    run = read_run(tmp_path / "decoded.mf4")

    assert len(run.frames) == 0 and run.notes == []
    read = {name: b.column(name) for b in run.signals.values() for name in b.names}
    for name, want in values.items():
        np.testing.assert_allclose(read[name], want, atol=1e-9, err_msg=name)
    speed = next(b for b in run.signals.values() if "EMS_EngSpeed" in b.names)
    np.testing.assert_array_equal(speed.timestamp_ns - speed.timestamp_ns[0], np.arange(400) * 10_000_000)
