"""``postproc residual`` and the report's residual section, end to end; bad input is one line, never a traceback."""

from __future__ import annotations

import json
import re

import pytest

from postproc.cli import main
from postproc.report.labels import row_label
from postproc.residual.loop import close_loop
from postproc.results.derive import loop_facts
from postproc.results.table import loop_table

KEYS = {"rms_before_pct", "rms_after_pct", "final_error_before_pct", "final_error_after_pct", "added_effects",
        "unexplained"}


def test_residual_command_prints_and_writes_what_the_loop_found(matrix, tmp_path, capsys):
    run = matrix[("seed1_25C", "alternator_recharge")]
    out_json, out_csv = tmp_path / "r.json", tmp_path / "r.csv"
    assert main(["residual", str(run["path"]), "--quiet", "--json", str(out_json), "--csv", str(out_csv)]) == 0
    written = json.loads(out_json.read_text())
    assert written == run["loop"]
    printed = capsys.readouterr().out
    rms = re.search(r"RMS (\d+\.\d+) -> (\d+\.\d+) pt", printed)
    expected = (written["rms_before_pct"], written["rms_after_pct"])
    assert (float(rms[1]), float(rms[2])) == pytest.approx(expected, abs=0.006)
    assert "+ alternator_recharge: 1/eta_alt" in printed and "(residual loop)" in printed
    header = out_csv.read_text().splitlines()[0].split(",")
    assert {"time_in_phase_s", "cold_distance_km", "before_cum_pct", "after_cum_pct", "alternator_recharge_cum_pct",
            "before_g_s", "after_g_s"} <= set(header)


def test_report_has_the_residual_section_and_summary_entry(matrix, matrix_analysis, tmp_path):
    run = matrix[("seed1_25C", "exhaust_heater")]
    assert main(["report", str(run["path"]), "--out", str(tmp_path), "--quiet"]) == 0
    entry = json.loads((tmp_path / "summary.json").read_text())["residual"]
    assert KEYS <= set(entry) and entry == run["loop"]
    page = (tmp_path / "report.html").read_text()
    section = page[page.index("<h2>Residual"):page.index("<h2>Cold against hot")]
    assert "The residual is not explained." in section and re.search(r"<li>0-\d+ s \(", section)
    assert "absorbed by the model&#x27;s readings: an effect outside the library may be present" in section
    assert section.count('src="data:image/png;base64,') == 1


def test_report_table1_rows_for_an_added_effect(matrix_analysis):
    o = matrix_analysis("seed1_10C", "raised_idle")
    a = o.analysis
    result = close_loop(loop_facts(a, o.derived))
    table = loop_table(a, o.derived.table, result)
    assert row_label(table[-1], a.cycle) == "+ raised idle speed (residual loop)"
    assert len(table) == len(o.derived.table) + 1
    (found,) = result.added  # the part Table 1's operating-points row already holds is not added again
    assert table[-1].increase_pct - table[-2].increase_pct == pytest.approx(found.share_pct - found.in_row_pct)
    gap_pct = (table[-1].fuel_g / a.bags.cold_g - 1.0) * 100.0
    assert abs(gap_pct) < abs(table[-2].fuel_g / a.bags.cold_g - 1.0) * 100.0  # closer to the cold bag than before


@pytest.mark.parametrize("argv, code, message", [
    (["residual", "{missing}"], 3, "no such file"),
    (["residual", "{run}", "--quiet", "--json", "{tmp}/no/such/dir/r.json"], 6, "cannot write"),
])
def test_bad_input_is_one_line_and_an_exit_code(matrix, tmp_path, capsys, argv, code, message):
    run = matrix[("seed1_25C", "none")]["path"]
    argv = [a.format(missing=tmp_path / "none.mcap", run=run, tmp=tmp_path) for a in argv]
    assert main(argv) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("postproc: error:") and message in err[0]


@pytest.mark.parametrize("option, value, message", [
    ("--min-gain", "1.5", "--min-gain must be between 0 and 1"), ("--max-rms", "0", "--max-rms must be positive"),
    ("--max-absorbed", "-1", "--max-absorbed must be positive"), ("--max-drift", "0", "--max-drift must be positive"),
    ("--max-move", "-1", "--max-move must be positive"), ("--max-move", "0", "--max-move must be positive"),
    ("--max-window", "-1", "--max-window must be positive"),
    ("--max-lookalike", "0", "--max-lookalike must be positive"),
])
def test_a_bad_bar_is_a_usage_error_in_one_line(tmp_path, capsys, option, value, message):
    """The loop's bars are options: out of range is exit 2 (README's exit table), judged before the run is read."""
    assert main(["residual", str(tmp_path / "run.mcap"), option, value]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("postproc: error:") and message in err[0]


def test_a_bad_bar_exits_2_from_the_installed_command(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "postproc.cli", "residual", str(tmp_path / "run.mcap"),
                           "--max-move", "-1"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().splitlines() == ["postproc: error: --max-move must be positive (a multiple of the "
                                                "rows' 95 % half-width)"]
