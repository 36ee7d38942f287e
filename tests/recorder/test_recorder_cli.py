"""``daq record`` end to end: ``daq simulate`` and the recorder as separate processes on a real
udp_multicast bus, stopped by real signals, the files opened by the real readers."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from asammdf import MDF
from tests.helpers.net import GROUP
from tests.helpers.frames import as_batch, assert_same_frames, faulty, mixed
from tests.helpers.paths import DBC
from tests.helpers.processes import daq, send, start_record, start_sender, stop, wait_for_frames

from coldphase.codec import decode_message, load_dbc
from coldphase.runfile import read_run
from coldphase.records import FLAG_RX
from daq.sim.ecu.signals import broadcast_frames
from daq.sim.simulator import SimConfig, simulate

pytestmark = pytest.mark.timeout(240)
SPEEDUP = 100
TEST_TOML = '[test]\ncycle = "US06"\nambient_degC = 25.0\nsoak_s = 0\n'


@pytest.fixture(scope="module")
def us06_frames():
    frames = broadcast_frames(simulate(SimConfig(cycle="us06")))
    frames.flags |= FLAG_RX
    return frames


def test_a_simulated_us06_is_recorded_whole_into_mcap_and_mf4(tmp_path, udp_env, us06_frames):
    """192,000 frames at 100x (~32,000 frames/s): every one in both files, in order, byte for byte."""
    test = tmp_path / "us06.test.toml"
    test.write_text(TEST_TOML)
    common = ("--interface", "udp_multicast", "--channel", GROUP, "--dbc", str(DBC), "--test", str(test),
              "--time-scale", str(SPEEDUP), "--quiet")
    mcap, mf4 = tmp_path / "us06.mcap", tmp_path / "us06.mf4"
    recorders = [start_record(mcap, *common, env=udp_env), start_record(mf4, *common, env=udp_env)]
    try:
        sim = daq("simulate", "--cycle", "us06", "--interface", "udp_multicast", "--channel", GROUP,
                  "--speedup", str(SPEEDUP), env=udp_env, timeout=180)
        assert sim.returncode == 0, sim.stderr
        assert f"sent {len(us06_frames)} frames" in sim.stderr
    finally:
        (code_term, err_term), (code_int, err_int) = stop(recorders[0], signal.SIGTERM), \
            stop(recorders[1], signal.SIGINT)
    assert (code_term, code_int) == (130, 130), err_term + err_int
    assert "Traceback" not in err_term + err_int

    for path in (mcap, mf4):
        run = read_run(path)
        assert run.complete and run.notes == [], (path, run.notes)
        assert_same_frames(run.frames, us06_frames)
        assert np.all(np.diff(run.frames.timestamp_ns) >= 0)
        ids, counts = np.unique(run.frames.arbitration_id, return_counts=True)
        assert dict(zip(ids.tolist(), counts.tolist())) == {0xC0: 60000, 0xD0: 60000, 0x1A0: 30000, 0x2B0: 30000,
                                                            0x3C0: 6000, 0x6E0: 6000}
        recorder = run.metadata["recorder"]
        assert recorder["time_scale"] == str(SPEEDUP) and recorder["recorder"].startswith("coldphase daq record ")
        assert "--time-scale" in recorder["command"]
        assert run.attachments["vehicle.dbc"] == DBC.read_bytes()
        assert run.metadata["test"]["test"]["cycle"] == "US06"
        assert run.quality["receiver_dropped"] == 0 and run.quality["frames"] == len(us06_frames)
        assert all(m["checksum_failures"] == m["frames_lost"] == m["wrong_dlc"] == 0
                   for m in run.quality["messages"].values())
        assert [e["kind"] for e in run.events] == ["can_timestamps"]
        # 100x: the 600 s cycle took >= 6 s of receive time (more on a loaded machine), stored as such, not
        # as the cycle's 600 s; time_scale says how to stretch it
        span_s = (run.frames.timestamp_ns[-1] - run.frames.timestamp_ns[0]) / 1e9
        assert 600 / SPEEDUP * 0.9 < span_s < 600 / 4

    # The MF4 is ASAM bus logging: asammdf decodes it with the DBC to the values cantools gives.
    with MDF(mf4) as mdf:
        decoded = mdf.extract_bus_logging({"CAN": [(str(DBC), 0)]})
        speed = decoded.get("EMS_EngSpeed").samples
    ems1 = us06_frames.data[us06_frames.arbitration_id == 0xC0]
    want = decode_message(ems1, load_dbc(DBC).get_message_by_name("EMS_1"))["EMS_EngSpeed"]
    np.testing.assert_allclose(speed, want)


def test_kill_9_loses_nothing_that_was_flushed_and_recover_closes_the_file(tmp_path, udp_env):
    """Flushed without being closed: killed once every frame is on disk, nothing may be missing."""
    common = ("--interface", "udp_multicast", "--channel", GROUP, "--dbc", str(DBC), "--quiet")
    mcap, mf4 = tmp_path / "killed.mcap", tmp_path / "killed.mf4"
    recorders = [start_record(mcap, *common, env=udp_env), start_record(mf4, *common, env=udp_env)]
    try:
        assert send("mixed", 20_000, GROUP, udp_env, rate=10_000) == "sent 20000"
        for path in (mcap, mf4):
            wait_for_frames(path, 20_000)
    finally:
        for process in recorders:
            process.kill()
            process.wait(30)
    want = as_batch(mixed(20_000))
    unclosed = read_run(mcap)
    assert not unclosed.complete
    assert_same_frames(unclosed.frames, want)

    for path in (mcap, mf4):
        recovered = daq("recover", str(path))
        assert recovered.returncode == 0, recovered.stderr
        assert "recovered 20000 frames" in recovered.stdout
        run = read_run(path)
        assert run.complete
        assert_same_frames(run.frames, want)
    with MDF(mf4) as mdf:  # the rebuilt MF4 is bus logging too
        assert len(mdf.get("CAN_DataFrame.ID").samples) == sum(1 for m in mixed(20_000)
                                                                if not (m.is_error_frame or m.is_remote_frame))


def test_kill_9_mid_stream_leaves_a_clean_prefix(tmp_path, udp_env):
    mcap = tmp_path / "mid.mcap"
    recorder = start_record(mcap, "--interface", "udp_multicast", "--channel", GROUP, "--quiet", env=udp_env)
    sender = start_sender("mixed", 60_000, GROUP, udp_env, rate=10_000)
    wait_for_frames(mcap, 3_000)  # a flush or more in, the 6 s burst still going
    recorder.kill()
    recorder.wait(30)
    sender.kill()
    sender.communicate(timeout=60)
    run = read_run(mcap)
    assert not run.complete and 3_000 <= len(run.frames) < 60_000
    assert_same_frames(run.frames, as_batch(mixed(60_000)).take(slice(0, len(run.frames))))


def test_faults_are_counted_in_the_file_and_two_buses_kept_apart(tmp_path, udp_env, udp_port):
    """A python-can configuration file, two groups as channels 0 and 1, known faults on channel 0."""
    config = tmp_path / "lab.ini"
    config.write_text(f"[bench]\ninterface = udp_multicast\nport = {udp_port}\n")
    out = tmp_path / "faults.mcap"
    other = "239.74.163.3"
    recorder = start_record(out, "--config", str(config), "--context", "bench", "--channel", GROUP,
                            "--channel", other, "--dbc", str(DBC), env=udp_env)
    try:
        send("faulty", 0, GROUP, udp_env)
        send("mixed", 700, other, udp_env)
        time.sleep(0.5)
    finally:
        code, err = stop(recorder, signal.SIGTERM)
    assert code == 130, err
    assert "0 dropped by the kernel, 5 invalid, 6 lost per alive counters" in err  # the summary line
    run = read_run(out)
    messages, expected, unknown = faulty()
    bus0 = run.frames.take(run.frames.channel == 0)
    bus1 = run.frames.take(run.frames.channel == 1)
    assert_same_frames(bus0, as_batch(messages))
    assert_same_frames(bus1, as_batch(mixed(700)))
    quality = run.quality
    for label, counts in expected.items():
        assert {k: quality["messages"][label][k] for k in counts} == counts
    assert quality["unknown_ids"]["0x555"] == unknown["0x555"]
    assert quality["messages"]["0x0C0@1"]["frames"] == 100  # mixed() carries clean EMS_1 frames too
    assert quality["messages"]["0x0C0@1"]["frames_lost"] == 0
    assert sum(quality["error_frames"].values()) == 100
    assert any(e["kind"] == "can_error_frames" for e in run.events)
    assert set(quality["buses"]) == {f"udp_multicast channel {GROUP}", f"udp_multicast channel {other}"}


def test_duration_ends_the_recording_with_status_0(tmp_path, udp_env):
    out = tmp_path / "short.mf4"
    done = daq("record", "--interface", "udp_multicast", "--channel", GROUP, "--out", str(out),
               "--duration", "1.5", env=udp_env)
    assert done.returncode == 0, done.stderr
    assert "recorded 0 frames" in done.stderr and "stopped after 1." in done.stderr
    run = read_run(out)
    assert run.complete and len(run.frames) == 0 and run.metadata["recorder"]["time_scale"] == "1"
