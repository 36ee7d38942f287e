"""Bad input is one line and a non-zero status, no file; a full disk stops cleanly and keeps what was flushed."""

from __future__ import annotations

import resource
import signal

import pytest
from tests.helpers.net import GROUP
from tests.helpers.frames import as_batch, assert_same_frames
from tests.helpers.paths import A2L, DBC
from tests.helpers.processes import daq, one_line_error, start_record, start_sender
from tests.helpers.sender import frames

from daq.cli import main
from coldphase.errors import EXIT_BAD_INPUT, EXIT_DEVICE, EXIT_DISK, EXIT_USAGE
from coldphase.runfile import read_run

BUS = ("--interface", "udp_multicast", "--channel", GROUP)


@pytest.fixture
def bad_files(tmp_path):
    (tmp_path / "bad.dbc").write_text("BO_ 12 this is not a DBC\n SG_ x : garbage\n")
    (tmp_path / "bad.test.toml").write_text("[test\ncycle = \n")
    (tmp_path / "taken.mcap").write_bytes(b"an earlier run")
    (tmp_path / "killed.mf4.journal.mcap").write_bytes(b"a journal")
    (tmp_path / "garbage.ini").write_text("{{{ not an ini file\n")
    (tmp_path / "bus.ini").write_text(f"[default]\ninterface = udp_multicast\nchannel = {GROUP}\n")
    return tmp_path


CASES = [
    (("--interface", "nosuchbus", "--channel", "x"), EXIT_BAD_INPUT, "unknown CAN interface"),
    (("--interface", "socketcan", "--channel", "nosuchcan0"), EXIT_DEVICE, "cannot open socketcan channel nosuchcan0"),
    (BUS + ("--dbc", "{d}/missing.dbc"), EXIT_BAD_INPUT, "DBC not found"),
    (BUS + ("--dbc", "{d}/bad.dbc"), EXIT_BAD_INPUT, "malformed DBC"),
    (BUS + ("--test", "{d}/missing.test.toml"), EXIT_BAD_INPUT, "cannot read test metadata"),
    (BUS + ("--test", "{d}/bad.test.toml"), EXIT_BAD_INPUT, "not valid TOML"),
    (BUS + ("--config", "{d}/missing.ini"), EXIT_BAD_INPUT, "no such file"),
    (BUS + ("--duration", "-1"), EXIT_BAD_INPUT, "--duration must be positive"),
    (BUS + ("--time-scale", "0"), EXIT_BAD_INPUT, "--time-scale must be positive"),
    # the command-line sweep (issue sweep43): each was a traceback, a hang or silently taken
    (BUS + ("--dbc", "{d}"), EXIT_BAD_INPUT, "cannot read DBC"),
    (BUS + ("--config", "{d}/garbage.ini"), EXIT_BAD_INPUT, "malformed python-can configuration"),
    (("--config", "{d}/bus.ini", "--context", "nope"), EXIT_BAD_INPUT, "has no [nope] section: it has [default]"),
    (BUS + ("--duration", "nan"), EXIT_BAD_INPUT, "--duration must be positive and finite"),
    (BUS + ("--duration", "inf"), EXIT_BAD_INPUT, "--duration must be positive and finite"),
    (BUS + ("--time-scale", "nan"), EXIT_BAD_INPUT, "--time-scale must be positive and finite"),
    (BUS + ("--time-scale", "inf"), EXIT_BAD_INPUT, "--time-scale must be positive and finite"),
    (BUS + ("--bitrate", "0"), EXIT_BAD_INPUT, "--bitrate must be a positive number"),
    (BUS + ("--a2l", str(A2L), "--xcp", "udp", "--xcp-host", "no.such.host.invalid", "--measure", "IgnAngleAct"),
     EXIT_DEVICE, "cannot resolve the XCP host 'no.such.host.invalid'"),
]


def _record(capsys, *args: str) -> tuple[int, str]:
    """The CLI's own entry point, in process: the same parsing and error reporting, without the start-up."""
    status = main(["record", *args])
    return status, capsys.readouterr().err


@pytest.mark.parametrize(("args", "status", "message"), CASES, ids=[c[2] for c in CASES])
def test_bad_input_is_one_line_and_no_file(bad_files, udp_env, capsys, args, status, message):
    out = bad_files / "run.mcap"
    code, err = _record(capsys, *[a.format(d=bad_files) for a in args], "--out", str(out))
    assert code == status
    assert message in one_line_error(err)
    assert not out.exists()


@pytest.mark.parametrize(("out", "message"), [
    ("run.txt", "must end in .mcap or .mf4"),
    ("taken.mcap", "exists: give --force"),
    ("killed.mf4", "run `daq recover"),
])
def test_an_output_that_would_lose_data_is_refused(bad_files, udp_env, capsys, out, message):
    before = {p.name: p.read_bytes() for p in bad_files.iterdir()}
    code, err = _record(capsys, *BUS, "--out", str(bad_files / out))
    assert code == EXIT_BAD_INPUT and message in one_line_error(err)
    assert {p.name: p.read_bytes() for p in bad_files.iterdir()} == before


@pytest.mark.parametrize("extra", [
    (),
    ("--a2l", str(A2L), "--xcp", "can", "--measure", "LambdaAct"),  # XCP on CAN needs the bus
    ("--channel", "vcan0", "--a2l", str(A2L), "--xcp", "udp", "--measure", "LambdaAct"),  # a channel, no interface
])
def test_no_interface_anywhere(tmp_path, monkeypatch, extra):
    """In a real process: nothing on the command line, in the environment or in ~/.canrc
    (XCP on Ethernet alone needs none: tests/xcp/test_xcp_only_record.py)."""
    for name in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_CONFIG"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    done = daq("record", "--out", str(tmp_path / "x.mcap"), *extra, env=None)
    assert done.returncode == EXIT_BAD_INPUT and "no CAN interface" in one_line_error(done.stderr)
    assert not (tmp_path / "x.mcap").exists()


def test_missing_out_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["record", *BUS])
    assert exit_.value.code == EXIT_USAGE


def _file_size_limit(limit: int):
    def limit_writes() -> None:  # in the child: writes past `limit` fail with EFBIG, as on a full disk
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return limit_writes


def test_a_full_disk_stops_with_exit_6_and_keeps_what_was_flushed(tmp_path, udp_env):
    out = tmp_path / "full.mcap"
    recorder = start_record(out, *BUS, "--dbc", str(DBC), "--quiet", env=udp_env,
                            preexec_fn=_file_size_limit(400_000))
    sender = start_sender("random", 200_000, GROUP, udp_env, rate=20_000)
    try:
        _, err = recorder.communicate(timeout=60)
    finally:
        sender.kill()
        sender.communicate()
    assert recorder.returncode == EXIT_DISK
    line = one_line_error(err)
    assert f"cannot write {out}" in line and "daq recover" in line, line
    run = read_run(out)
    assert len(run.frames) > 10_000
    assert_same_frames(run.frames, as_batch(frames("random", 200_000)).take(slice(0, len(run.frames))))
    assert daq("recover", str(out)).returncode == 0
    assert len(read_run(out).frames) == len(run.frames)
