"""`daq simulate`'s options as a user gets them wrong (the command-line sweep): one line, its exit code, nothing
written, nothing published; a test sheet or truth beside the run is never replaced without --force."""

from __future__ import annotations

import pytest

from coldphase.errors import EXIT_BAD_INPUT, EXIT_USAGE
from daq.cli import main
from tests.helpers.processes import one_line_error

BUS = ["--interface", "virtual", "--channel", "sweep43", "--cycle", "us06", "--quiet"]

CASES = [
    (["--seed", "-1", "--out", "{d}/run.mcap"], EXIT_BAD_INPUT, "--seed must not be negative"),  # was a traceback
    (["--soak", "nan", "--out", "{d}/run.mcap"], EXIT_BAD_INPUT, "--soak must be between 0 and 604800 s"),
    (["--soak", "inf", "--out", "{d}/run.mcap"], EXIT_BAD_INPUT, "--soak must be between 0 and 604800 s"),
    ([*BUS, "--speedup", "nan"], EXIT_BAD_INPUT, "--speedup must be a positive number"),  # was a traceback
    ([*BUS, "--start-delay", "inf"], EXIT_BAD_INPUT, "--start-delay must be a number of seconds"),  # waited forever
    ([*BUS, "--bitrate", "0"], EXIT_BAD_INPUT, "--bitrate must be a positive number"),
    ([*BUS, "--xcp", "udp", "--xcp-port", "0"], EXIT_BAD_INPUT, "--xcp-port 0 out of range (1-65535)"),
    ([*BUS, "--xcp-locked", "daq"], EXIT_USAGE, "--xcp-locked locks the XCP slave's resources: give --xcp too"),
    # an option of the other mode: --interface with --out published in real time and wrote nothing
    (["--out", "{d}/run.mcap", "--interface", "virtual"], EXIT_USAGE, "--interface publishes on a bus: not with --out"),
    (["--out", "{d}/run.mcap", "--xcp", "udp"], EXIT_USAGE, "--xcp publishes on a bus: not with --out"),
    (["--out", "{d}/run.mcap", "--truth", "{d}/t.json"], EXIT_USAGE, "--truth publishes on a bus: not with --out"),
]


@pytest.mark.parametrize(("args", "status", "message"), CASES, ids=[f"{c[0][0]} {c[0][1]}" for c in CASES])
def test_a_wrong_option_is_one_line_and_writes_nothing(tmp_path, capsys, args, status, message):
    assert main(["simulate", *[a.format(d=tmp_path) for a in args]]) == status
    assert message in one_line_error(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_a_test_sheet_or_truth_beside_the_run_is_kept_without_force(tmp_path, capsys):
    """--out RUN writes RUN.test.toml and RUN.truth.json too: an earlier sheet (the lab's bags) was replaced unsaid."""
    sheet = tmp_path / "run.test.toml"
    sheet.write_text("[bags]\nphase1_fuel_g = 337.0\n")
    assert main(["simulate", "--out", str(tmp_path / "run.mcap"), "--quiet"]) == EXIT_BAD_INPUT
    assert one_line_error(capsys.readouterr().err) == f"daq: error: {sheet} exists: give --force to overwrite it"
    assert sheet.read_text() == "[bags]\nphase1_fuel_g = 337.0\n" and not (tmp_path / "run.mcap").exists()
    truth = tmp_path / "bus.truth.json"
    truth.write_text("{}")
    assert main(["simulate", *BUS, "--truth", str(truth)]) == EXIT_BAD_INPUT
    assert one_line_error(capsys.readouterr().err) == f"daq: error: {truth} exists: give --force to overwrite it"
    assert truth.read_text() == "{}"
