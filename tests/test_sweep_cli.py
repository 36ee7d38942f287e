"""benchmarks/sweep_cli.py, the command-line bad-input sweep: its case list, its classes, and one cheap group of
its cases run for real (`daq a2l info` / `find`, each a process), which guards the sweep's fixes and the script
together. It runs without the shared inputs: the two cases on XCPlite's A2L are skipped, as the script does."""

from __future__ import annotations

import csv

from tests.helpers.benchmarks import load_benchmark

sweep = load_benchmark("sweep_cli")


def test_the_case_list_is_the_sweeps_802_with_unique_names(tmp_path):
    cases = sweep.build(sweep.Inputs(tmp_path / "in", tmp_path / "shared"))
    assert len(cases) == 802
    assert len({c.name for c in cases}) == 802
    assert sum(c.nobody for c in cases) == 51  # unreadable inputs, unwritable folders, an unreadable sheet
    assert sum(c.sigint is not None for c in cases) == 6


def test_cases_change_one_thing_of_the_base():
    base = ["daq", "x", "--out", "a", "--n", "1", "--m", "a"]
    assert sweep.swap(base, "a", "b") == ["daq", "x", "--out", "a", "--n", "1", "--m", "b"]  # the last: an option's
    assert sweep.set_opt(base, "--n", "2") == ["daq", "x", "--out", "a", "--n", "2", "--m", "a"]
    assert sweep.set_opt(base, "--k", "") == [*base, "--k", ""]
    assert sweep.without(base, "--n") == ["daq", "x", "--out", "a", "--m", "a"]
    assert sweep.set_key("b", "nan")("[t]\na = 1\nb = 2.5  # why\nb = 3\n") == "[t]\na = 1\nb = nan\nb = 3\n"
    assert sweep.drop_table("t")("[s]\nx = 1\n[t]\ny = 2\n[u]\nz = 3\n") == "[s]\nx = 1\n[u]\nz = 3\n"


def test_what_a_user_sees_is_classed():
    case = sweep.Case("c", [])
    usage = "usage: daq a2l find [-h]\ndaq a2l find: error: argument --limit: invalid int value: 'abc'\n"
    assert sweep.classify(case, 2, "", usage, False)[0] == "OK"
    assert sweep.classify(case, 3, "", "daq: error: no\n", False) == ("OK", "rc=3: daq: error: no")
    assert sweep.classify(case, 3, "", "a\ndaq: error: no\n", False)[0] == "MULTILINE"
    assert sweep.classify(case, 0, "", "", False)[0] == "SILENT"
    assert sweep.classify(sweep.Case("c", [], ok0=True), 0, "", "", False)[0] == "OK"
    trace = "Traceback (most recent call last):\n  File \"x\", line 1\nValueError: bad\n"
    assert sweep.classify(case, 1, "", trace, False) == ("TRACEBACK", "ValueError: bad")
    assert sweep.classify(case, -9, "", "", True)[0] == "HANG"
    ctrl_c = sweep.Case("c", [], sigint=1.0)
    assert sweep.classify(ctrl_c, 130, "", "daq: interrupted\n", False)[0] == "OK"
    assert sweep.classify(ctrl_c, 0, "", "", False)[0] == "SILENT"


def test_the_a2l_commands_refuse_every_bad_input_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(sweep.ENV, str(tmp_path / "no-shared"))  # the same cases wherever the shared inputs are
    table = tmp_path / "sweep.tsv"
    assert sweep.main(["--only", "a2l-", "--tsv", str(table), "--timeout", "30"]) == 0
    with open(table) as f:
        rows = {row["case"]: row for row in csv.DictReader(f, delimiter="\t")}
    shown = capsys.readouterr().out
    assert len(rows) == 25  # and the two on XCPlite's A2L skipped, with the reason
    assert "a2l-info/xcplite" not in rows and "skipped 2 cases: the shared inputs are not in" in shown
    assert {row["outcome"] for row in rows.values()} == {"OK"}  # no traceback, hang, silent or multi-line case
    limit, mcap = rows["a2l-find/--limit=0"], rows["a2l-info/mcap"]
    assert limit["rc"] == "2" and "--limit must be at least 1" in limit["detail"]
    assert mcap["rc"] == "3" and "not an A2L file" in mcap["detail"]
    assert "| TRACEBACK | 0 |" in shown and "| HANG | 0 |" in shown
