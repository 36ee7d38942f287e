"""Files other tools wrote (tests/helpers/foreign.py) through every command: a result, or one line and
exit 3 or 5, never a traceback.

Most commands run in-process through their ``main()`` (a subprocess costs ~2 s of imports each, 50
of them would cost more than the rest of this file); ``postproc report`` on the MDF 3 run, ``daq
recover`` and ``postproc fit-friction`` on a foreign MCAP, and ``postproc batch`` over the whole
corpus run as real CLI subprocesses.
"""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

from coldphase.runfile import read_run
from coldphase.shipped import SIM_ENGINE
from daq.cli import main as daq_main
from postproc.cli import main as postproc_main
from tests.helpers.foreign import BAGS_ONLY, ForeignFile

pytestmark = pytest.mark.timeout(900)  # two whole reports and a batch: minutes on a loaded 2-core machine

ANSWERS = (0, 3, 5)  # a result, bad input (unsupported), or data that cannot answer
COMMANDS = ("report", "residual", "fit-friction", "fit-motoring", "recover")
# The corpus was recorded from the simulated car by other tools: a lab names the car's engine file, as here
# (without it, a run not of `daq simulate` is refused rather than given the simulated car's engine).
ENGINE = ["--engine", str(SIM_ENGINE)]


def _argv(command: str, path: Path, out: Path) -> tuple[object, list[str]]:
    if command == "recover":
        return daq_main, ["recover", str(path), "--out", str(out / f"recovered_{path.name}")]
    extra = ["--out", str(out / path.stem)] if command == "report" else []
    return postproc_main, [command, str(path), *extra, *ENGINE, "--quiet"]


def _one_line_or_result(code: int, err: str, what: str) -> None:
    assert "Traceback" not in err, what + "\n" + err
    assert code in ANSWERS, (what, code, err)
    if code:
        assert len(err.strip().splitlines()) == 1, (what, err)


def _held(path: Path) -> str:
    """What the reader got out of the file, for the fault table."""
    try:
        run = read_run(path)
    except Exception as error:  # noqa: BLE001 - a refusal is what the table says then
        return f"refused: {type(error).__name__}"
    samples = sum(b.values.size for b in run.signals.values())
    return f"{len(run.frames):,} frames, {samples:,} samples"


def _row(file: ForeignFile, codes: dict[str, int], batch_status: str) -> tuple[str, str, str, str, str]:
    """The fault-table row of one foreign file: key, fault, trials (commands run), what was read, outcome."""
    outcome = ", ".join(f"{command} {code}" for command, code in codes.items()) + f"; batch row {batch_status}"
    return (f"foreign_{file.path.stem}", f"{file.kind} ({file.writer})", f"{len(codes) + 1} commands",
            _held(file.path), f"exit codes {outcome}; one line each, no traceback")


def _subprocess(argv: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *argv], capture_output=True, text=True, timeout=240)


def _in_process(main, argv: list[str]) -> tuple[int, str]:
    """``main(argv)`` with its stderr captured; any exception other than a user error escapes (a bug)."""
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        code = main(argv)
    return code, err.getvalue()


@pytest.fixture(scope="module")
def batch_rows(foreign_small, foreign_full, tmp_path_factory) -> tuple[dict[str, dict], Path]:
    """`postproc batch` over the whole corpus, once, as a real subprocess (one worker: the runs are few)."""
    import pandas as pd

    out = tmp_path_factory.mktemp("foreign_batch")
    files = [str(f.path) for f in foreign_small + foreign_full]
    done = _subprocess(["postproc.cli", "batch", *files, "--out", str(out), "--workers", "1", *ENGINE, "--quiet"])
    _one_line_or_result(done.returncode, done.stderr, "batch")
    assert done.returncode == 0, done.stderr
    table = pd.read_parquet(out / "fleet.parquet")
    return {r["run_name"]: r for r in table.to_dict("records")}, out


def test_whole_foreign_runs_give_the_same_result_as_each_other(foreign_full, tmp_path, batch_rows, fault_row):
    """INCA's MDF 3.30 (physical channels, decoded by asammdf) and CANape's MDF 4.11 (bus logging on two
    CAN channels) of one simulated run: the same shares, and the measured excess is the bags' own."""
    canape, inca = foreign_full
    codes = {f.name: {} for f in foreign_full}
    for file in foreign_full:
        for command in COMMANDS:
            if (file, command) == (inca, "report"):
                done = _subprocess(["postproc.cli", "report", str(inca.path), "--out", str(tmp_path / inca.path.stem),
                                    *ENGINE, "--quiet"])
                code, err = done.returncode, done.stderr
            else:
                main, argv = _argv(command, file.path, tmp_path)
                code, err = _in_process(main, argv)
            _one_line_or_result(code, err, f"{command} {file.name}")
            codes[file.name][command] = code
        assert codes[file.name]["report"] == 0 and codes[file.name]["residual"] == 0
    shares = [json.loads((tmp_path / f.path.stem / "summary.json").read_text())["increase_pct"] for f in foreign_full]
    assert shares[0] == pytest.approx(shares[1], abs=1e-9)
    bags = dict(line.split(" = ") for line in BAGS_ONLY.splitlines()[1:])
    cold, hot = float(bags["phase1_fuel_g"]), float(bags["phase3_fuel_g"])
    assert shares[0]["measured"] == pytest.approx((cold / hot - 1) * 100, abs=1e-4)  # summary.json keeps 4 decimals
    assert 0 < shares[0]["model_total"] < 2 * shares[0]["measured"]
    notes = json.loads((tmp_path / inca.path.stem / "summary.json").read_text())["data_quality"]["notes"]
    assert any("MDF 3.30" in n for n in notes) and not any("DBC embedded" in n or "embedded DBC" in n for n in notes)
    rows, out = batch_rows
    page = (out / "fleet.html").read_text()
    for file in foreign_full:
        row = rows[file.name]
        assert row["status"] == "ok" and row["measured_pct"] == pytest.approx(shares[0]["measured"])
        assert list(row["metadata_missing"]) == ["vehicle", "cycle", "ambient_degC", "soak_s", "fuel name"]
        assert file.name in page
        fault_row(*_row(file, codes[file.name], "ok"))


def test_small_foreign_files_are_one_line_each_through_every_command(foreign_small, tmp_path, batch_rows, fault_row):
    rows, out = batch_rows
    mcap = next(f for f in foreign_small if f.path.suffix == ".mcap")
    for file in foreign_small:
        codes = {}
        for command in COMMANDS:
            main, argv = _argv(command, file.path, tmp_path)
            code, err = _in_process(main, argv)
            _one_line_or_result(code, err, f"{command} {file.name}")
            codes[command] = code
        assert codes["report"] in (3, 5), "a few seconds of traffic cannot hold two FTP-75 phases"
        row = rows[file.name]
        assert row["status"] == "error" and row["error_kind"] in ("BadInputError", "DataError"), row["error"]
        fault_row(*_row(file, codes, "error, " + row["error_kind"]))
    for argv in (["daq.cli", "recover", str(mcap.path)], ["postproc.cli", "fit-friction", str(mcap.path), "--quiet"]):
        done = _subprocess(argv)
        _one_line_or_result(done.returncode, done.stderr, " ".join(argv))
    assert "another layout" in _subprocess(["postproc.cli", "report", str(mcap.path), "--out", str(tmp_path)]).stderr
    page = (out / "fleet.html").read_text()
    assert ">nan<" not in page.lower()
    assert f"{len(foreign_small)} runs failed" in page


def test_batch_of_lab_runs_writes_the_fleet_page_with_a_row_per_run(foreign_small, foreign_full, batch_rows,
                                                                     fault_row):
    rows, out = batch_rows
    assert set(rows) == {f.name for f in foreign_small + foreign_full}
    assert all(r["error_kind"] != "bug" for r in rows.values()), [r["error"] for r in rows.values()]
    page = (out / "fleet.html").read_text()
    assert all(name in page for name in rows)
    fault_row("foreign_batch", "`postproc batch` over the foreign corpus: lab test sheets with only the bags "
              "(no vehicle, cycle, ambient, effects or seed)", len(rows),
              f"{sum(r['status'] == 'ok' for r in rows.values())} runs analysed",
              "fleet.html with a row per run, '-' for what the sheet lacks, `metadata_missing` naming it")
