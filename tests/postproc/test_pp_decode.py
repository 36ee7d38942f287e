"""Decoding: the same values as cantools, and the contract's checks counted exactly."""

from __future__ import annotations

import numpy as np
import pytest

from coldphase.codec import load_dbc
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FrameBatch
from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate
from postproc import names
from postproc.pipeline.align import align, resample
from postproc.pipeline.decode import Series, decode, unwrap_counter

DBC = load_dbc()
EMS_1, EMS_2, TCM = 0x0C0, 0x0D0, 0x6E0


@pytest.fixture(scope="module")
def frames() -> FrameBatch:
    """The first minute of a simulated FTP-75's bus traffic."""
    batch = broadcast_frames(simulate(SimConfig(ambient_degc=20.0, seed=3)))
    return batch.take(batch.timestamp_ns < batch.timestamp_ns[0] + 60_000_000_000)


def _decode(frames: FrameBatch):
    return decode(frames, {}, DBC, int(frames.timestamp_ns[0]))


def test_values_match_cantools_frame_by_frame(frames: FrameBatch):
    decoded = _decode(frames)
    rng = np.random.default_rng(0)
    for message in DBC.messages:
        rows = np.flatnonzero(frames.arbitration_id == message.frame_id)
        for k in rng.choice(rows.size, 40, replace=False):
            expected = DBC.decode_message(message.frame_id, bytes(frames.data[rows[k]]), decode_choices=False)
            for name, value in expected.items():
                if name.endswith(("_Counter", "_Checksum")):
                    continue
                got = decoded.series[name].values[k]
                if name.startswith("TC_Ch") and value > 1372:  # open thermocouple: no reading
                    assert np.isnan(got)
                else:
                    assert got == pytest.approx(value, abs=1e-9), name


def test_clean_traffic_has_no_findings(frames: FrameBatch):
    quality = _decode(frames).quality
    assert quality.invalid == 0 and quality.lost == 0 and not quality.unknown_ids
    ems1 = next(m for m in quality.messages if m.name == "EMS_1")
    assert ems1.frames == ems1.valid == 6000  # 60 s at 10 ms


def test_bad_checksum_bad_dlc_lost_frames_unknown_ids_and_error_frames_are_counted(frames: FrameBatch):
    data = frames.data.copy()
    dlc = frames.dlc.copy()
    ids = frames.arbitration_id.copy()
    flags = frames.flags.copy()
    ems1 = np.flatnonzero(ids == EMS_1)
    ems2 = np.flatnonzero(ids == EMS_2)
    data[ems1[100:107], 7] ^= 0x55                       # 7 checksum failures
    data[ems1[200], 0] ^= 0x01                           # a flipped data bit: the checksum catches it
    dlc[ems2[300:303]] = 6                               # 3 wrong DLCs
    ids[ems2[400:402]] = 0x123                           # 2 frames of an id the DBC does not know
    flags[ems2[500]] |= FLAG_ERROR                       # an error frame
    ids[ems2[600]] = 0x0C0                               # EMS_1's id as an extended frame: not EMS_1
    flags[ems2[600]] |= FLAG_EXTENDED
    data[ems1[3001]] = data[ems1[3000]]                  # a repeated frame (same counter): stale, excluded
    keep = np.ones(len(frames), bool)
    keep[ems1[1000:1005]] = False                        # 5 lost in a row: counter jumps by 6
    keep[ems1[2000:2020]] = False                        # 20 lost: more than a counter turn, seen in the time
    damaged = FrameBatch(frames.timestamp_ns, frames.channel, ids, flags, dlc, data).take(keep)
    quality = _decode(damaged).quality
    m1 = next(m for m in quality.messages if m.name == "EMS_1")
    m2 = next(m for m in quality.messages if m.name == "EMS_2")
    assert (m1.bad_checksum, m1.bad_dlc, m1.bad_counter, m1.lost) == (8, 0, 1, 25)
    assert m1.valid == 6000 - 25 - 8 - 1
    # EMS_2 loses the 2 re-labelled, the error frame and the extended one: 4 counter steps of 1 frame each
    assert (m2.bad_checksum, m2.bad_dlc, m2.lost) == (0, 3, 4)
    assert quality.unknown_ids == {0x123: 2, 0x0C0: 1}  # the extended 0x0C0 is no message of the DBC
    assert quality.error_frames == 1


def test_key_off_gap_is_not_loss(frames: FrameBatch):
    t = frames.timestamp_ns
    later = np.where(t >= t[0] + 30_000_000_000, t + 600_000_000_000, t)  # a 600 s soak after 30 s
    quality = _decode(FrameBatch(later, frames.channel, frames.arbitration_id, frames.flags, frames.dlc,
                                 frames.data)).quality
    m1 = next(m for m in quality.messages if m.name == "EMS_1")
    assert m1.lost == 0
    assert [round(d) for _, d in m1.gaps] == [600]


def test_open_thermocouple_is_missing_not_hot(frames: FrameBatch):
    decoded = _decode(frames)
    tcm = next(m for m in decoded.quality.messages if m.name == "TCM_Thermo")
    assert tcm.out_of_range == {"TC_Ch2": tcm.valid, "TC_Ch3": tcm.valid, "TC_Ch4": tcm.valid}
    assert np.all(np.isnan(decoded.series["TC_Ch2"].values))
    assert np.all(np.isfinite(decoded.series[names.OIL].values))


def test_fuel_counter_unwraps_through_wraps_and_restarts_at_key_on():
    t = np.array([0.0, 0.01, 0.02, 0.03, 700.0, 700.01])
    raw = np.array([65_000, 65_500, 200, 900, 50, 400])  # wraps once, then key-off, key-on (reset to 0)
    # 500 + (200 + 65536 - 65500) + 700, then the restart counts its 50 uL since key-on, then 350
    assert unwrap_counter(t, raw, 65536).tolist() == [0, 500, 736, 1436, 1486, 1836]


def test_fuel_counter_agrees_with_the_injector_estimate(frames: FrameBatch):
    """Both come from the ECU's injector model: the counter's uL are its integral (contract)."""
    run = simulate(SimConfig(ambient_degc=20.0, seed=3))
    from daq.sim.ecu.signals import ecu_samples
    signals = ecu_samples(run)
    all_frames = broadcast_frames(run)
    decoded = decode(all_frames, signals, DBC, int(all_frames.timestamp_ns[0]))
    table = align(decoded.series)
    phase = table[table["time_s"] < 505.0]
    counter_g = (phase[names.FUEL_COUNTER_UL].iloc[-1] - phase[names.FUEL_COUNTER_UL].iloc[0]) * 0.745e-3
    injector_g = phase[names.INJ_FUEL].sum() * 0.1
    assert counter_g == pytest.approx(injector_g, rel=0.003)


def test_resampling_averages_fast_signals_and_keeps_gaps_empty():
    t = np.arange(0.0, 10.0, 0.01) + 0.003
    ramp = Series(t, 2.0 * t, "", "test", "continuous")
    binned = resample(ramp, 100)
    centres = (np.arange(100) + 0.5) * 0.1
    # bin k holds samples at k/10 + 0.003 ... + 0.093: their mean time is the centre - 0.002
    assert binned[:99] == pytest.approx(2.0 * (centres[:99] - 0.002), abs=1e-9)
    # a 100 ms signal is interpolated to the bin centres; a 5 s hole stays empty
    slow_t = np.concatenate([np.arange(0.0, 3.0, 0.1), np.arange(8.0, 10.0, 0.1)])
    slow = resample(Series(slow_t, slow_t, "", "test", "continuous"), 100)
    assert slow[10] == pytest.approx(1.05)
    assert np.all(np.isnan(slow[31:80])) and np.isfinite(slow[81])
    # a 10 ms flag becomes the fraction of the bin it was set
    flag = Series(t, (t % 1.0 < 0.55).astype(float), "", "test", "boolean")
    assert resample(flag, 100)[5] == pytest.approx(0.5, abs=0.11)
