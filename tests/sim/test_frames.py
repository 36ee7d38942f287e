"""The simulated car's frames are what the DBC says: they decode with cantools to the simulated values."""

from __future__ import annotations

import numpy as np
import pytest

from coldphase.codec import load_dbc
from daq.sim.ecu.signals import SCHEDULE_MS, broadcast_frames, ecu_samples


@pytest.fixture(scope="module")
def frames(ftp75_25c):
    return broadcast_frames(ftp75_25c)


@pytest.fixture(scope="module")
def db():
    return load_dbc()


def rows_of(frames, db, name):
    return np.flatnonzero(frames.arbitration_id == db.get_message_by_name(name).frame_id)


def test_periods_and_counts(frames, db, ftp75_25c):
    driven_s = sum(s["end_s"] - s["start_s"] for s in ftp75_25c.segments if s["driven"])
    for name, (period_ms, _, ecu_powered) in SCHEDULE_MS.items():
        rows = rows_of(frames, db, name)
        span_s = driven_s if ecu_powered else ftp75_25c.segments[-1]["end_s"]
        assert len(rows) == pytest.approx(span_s * 1000 / period_ms, rel=0.001)
        gaps_ms = np.diff(frames.timestamp_ns[rows]) / 1e6
        assert np.median(gaps_ms) == pytest.approx(period_ms, abs=0.2)
    assert np.all(np.diff(frames.timestamp_ns) >= 0)


def test_frames_decode_with_cantools_to_simulated_values(frames, db, ftp75_25c):
    c = ftp75_25c.columns
    t0 = ftp75_25c.config.start_epoch_s
    checked = 0
    for i in range(0, len(frames), 997):
        message = db.get_message_by_frame_id(int(frames.arbitration_id[i]))
        decoded = message.decode(bytes(frames.data[i, :message.length]), decode_choices=False)
        t = frames.timestamp_ns[i] / 1e9 - t0
        if message.name == "EMS_1":
            rpm = np.interp(t, ftp75_25c.time_s, c["engine_rpm"])
            assert decoded["EMS_EngSpeed"] == pytest.approx(rpm, abs=30.0)
            checked += 1
        elif message.name == "ESP_1":
            kmh = 3.6 * np.interp(t, ftp75_25c.time_s, c["speed_mps"])
            assert decoded["ESP_VehicleSpeed"] == pytest.approx(kmh, abs=0.5)
            checked += 1
        elif message.name == "TCM_Thermo":
            oil = np.interp(t, ftp75_25c.time_s, c["oil_degc"])
            assert decoded["TC_Ch1_OilSump"] == pytest.approx(oil, abs=0.2)
            assert decoded["TC_Ch2"] == pytest.approx(3276.7)          # open thermocouple, raw 0x7FFF
            checked += 1
    assert checked > 300


@pytest.mark.parametrize("name", ["EMS_1", "EMS_2"])
def test_counters_and_checksums(frames, db, name):
    message = db.get_message_by_name(name)
    data = frames.data[rows_of(frames, db, name), :8].astype(np.int64)
    expected = (data[:, :7].sum(axis=1) + (message.frame_id & 0xFF)) % 256
    assert np.array_equal(data[:, 7], expected)
    counter = data[:, 6] & 0x0F
    assert np.all((np.diff(counter) % 16) == 1)


def test_fuel_counter_wraps_and_matches_the_ecu_estimate(frames, db, ftp75_25c):
    message = db.get_message_by_name("EMS_2")
    rows = rows_of(frames, db, "EMS_2")
    raw = frames.data[rows, 0].astype(np.int64) | (frames.data[rows, 1].astype(np.int64) << 8)
    steps = np.diff(raw)
    wraps = np.flatnonzero(steps < -30000)
    assert len(wraps) >= 4        # ~400 ml per phase: the 16-bit uL counter wraps several times
    # Unwrap phase 1 (until the soak gap) and compare with the true fuel: ~3 % low, like the ECU.
    ts = frames.timestamp_ns[rows]
    key_off = np.flatnonzero(np.diff(ts) > 10e9)[0]
    unwrapped = np.concatenate([[0], np.cumsum(np.where(steps[:key_off] < -30000, steps[:key_off] + 65536,
                                                        steps[:key_off]))]) + raw[0]
    litres = unwrapped[-1] / 1e6
    true_l = ftp75_25c.truth["fuel_l"]["phase1"] + ftp75_25c.truth["fuel_l"]["phase2"]
    assert litres / true_l == pytest.approx(0.968, abs=0.01)
    assert message.length == 8


def test_ecu_rasters(ftp75_25c):
    ecu = ecu_samples(ftp75_25c)
    fast, slow = ecu["10ms"], ecu["100ms"]
    assert fast.names == ["IgnAngleAct", "IgnAngleMbt", "ExhValveOpen", "LambdaAct", "InjFuelMassFlow"]
    assert slow.names == ["CatHeatActive"]
    assert np.median(np.diff(fast.timestamp_ns)) == 10_000_000
    retard = fast.values[:, 1] - fast.values[:, 0]
    assert retard.max() > 15.0
    assert set(np.unique(slow.values[:, 0])) == {0.0, 1.0}
