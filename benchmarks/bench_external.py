"""The lab workflow on recordings of an engine this project did not model, each share against its truth.

For the data in ``<repo>/../shared/data/external`` (or ``$COLDPHASE_EXTERNAL_DATA``; README there):

1. the engine file from the lab's ``engine.json`` (``python -m postproc.lab_engine``; the oil's
   datasheet and the TCU's lock-up rule from ``engine.json`` or the data's README);
2. ``postproc fit-friction dyno_warmup.mf4 --channels docs/channels/dyno-bench.toml --write-engine``
   writes every reading of the fit (i, its sigma, UA, the dyno's fuel flow, the ridge readings)
   into the engine file: the README's lab workflow, as subprocesses; ``--engine-variant`` then
   keeps a deliberately thin copy of it (``ua-i``: i and UA only; ``disp-fuel-ua``: displacement,
   fuel and UA only) to measure coverage with what a lab may hand over;
3. ``postproc report`` and ``postproc residual`` on each ``ext_NN.mf4`` (subprocesses, as a
   user runs them), read back from summary.json and ``--json``;
4. per run: each share against the truth's one-at-a-time share, its interval and whether the
   interval holds the truth; the residual loop's findings against the effects present; then a
   summary line.

What each row is compared with (truth.json ``mechanisms_one_at_a_time``): lubricant - friction,
catalyst ignition - spark, catalyst EVVT - evo, engine hardware - hardware. The operating-points
row is the hot map along the cold phase's speed and torque minus along the hot phase's, so it
holds whatever moves the cold phase's operating points: the raised cold idle (fast_idle), the
lock-up held off in cold gearbox oil (cold_lockup), an inhibited lock-up where present
(tcc_inhibit) and the two drivers' differences (driver_trace_difference_g); that sum is its truth.
The one-at-a-time shares do not add up (interaction_g), so no row can be closer than that allows.

    python benchmarks/bench_external.py [--runs ext_01,ext_03] [--engine-variant full|ua-i|disp-fuel-ua]
        [--json OUT] [--keep DIR] [--widths-by-term] [-- REPORT_OPTIONS...]

e.g. ``-- --evo-loss polytropic --friction-temperature film``. ``--widths-by-term`` analyses each run
once more in this process (the default model options) and prints what each term of the 95 % intervals
costs in width (results/derive.py ``width_terms``). Exit 0 whatever the numbers (it measures); 5 when
the data are missing.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = "COLDPHASE_EXTERNAL_DATA"
BENCH_MAP = ROOT / "docs" / "channels" / "dyno-bench.toml"

PAPER_ROWS = {"lubricant": ("friction",), "catalyst_ignition": ("spark",), "catalyst_evvt": ("evo",),
              "engine_hardware": ("hardware",)}
OPERATING_POINT_PARTS = ("fast_idle", "cold_lockup", "tcc_inhibit")  # + the drivers' difference
CANDIDATE_TRUTH = {"cold_enrichment": "enrichment", "alternator_recharge": "alternator",
                   "tcc_inhibit": "tcc_inhibit", "gearbox_oil_drag": "trans_drag"}
BASE_RULES = {"raised_idle": "fast_idle"}  # present in every run, not an undeclared effect
ABSENT_EVERYWHERE = ("crankcase_vapour",)


def data_dir() -> Path:
    """``$COLDPHASE_EXTERNAL_DATA``, else ``<repo>/../shared/data/external``."""
    return Path(os.environ.get(ENV) or ROOT.parent / "shared" / "data" / "external")


def _cli(*args: str | Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("postproc")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "postproc.cli"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, cwd=ROOT)


def oil_datasheet(data: Path, lab: dict) -> tuple[float, float] | None:
    """nu40, nu100 (mm2/s): engine.json's ``oil`` if it has one, else the README's datasheet line."""
    oil = lab.get("oil") or {}
    if "nu40_mm2_s" in oil and "nu100_mm2_s" in oil:
        return float(oil["nu40_mm2_s"]), float(oil["nu100_mm2_s"])
    readme = data / "README.md"
    text = readme.read_text() if readme.exists() else ""
    m = re.search(r"([\d.]+)\s*mm2/s at 40\s*degC,\s*([\d.]+)\s*mm2/s at 100\s*degC", text)
    return (float(m.group(1)), float(m.group(2))) if m else None


def lockup_calibration(data: Path, lab: dict) -> float | None:
    """The TCU's declared lock-up rule (gearbox oil it waits for, degC): engine.json's ``transmission``, else
    the data's README sentence. A calibration the lab knows, not an undeclared effect."""
    declared = (lab.get("transmission") or {}).get("lockup_min_oil_degC")
    if declared is not None:
        return float(declared)
    readme = data / "README.md"
    text = readme.read_text() if readme.exists() else ""
    m = re.search(r"lock-up\s+that\s+waits\s+for\s+gearbox\s+oil\s+above\s+(-?[\d.]+)\s*degC", text)
    return float(m.group(1)) if m else None


@dataclass
class Setup:
    engine: Path
    fit: dict
    fit_rc: int
    oil: tuple[float, float] | None
    notes: list[str] = field(default_factory=list)


def _lab_cli(*args: str | Path) -> subprocess.CompletedProcess:
    """``python -m postproc.lab_engine ...`` as a user runs it."""
    return subprocess.run([sys.executable, "-m", "postproc.lab_engine", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT)


def lab_commands(data: Path, work: Path) -> tuple[list[str | Path], list[str | Path]]:
    """The README's first two lab-workflow commands (convert, fit), with what the data's README declares: the
    converter's arguments and fit-friction's (the third, report, is ``run_one``'s)."""
    lab = json.loads((data / "engine.json").read_text())
    convert: list[str | Path] = [data / "engine.json", "--out", work / "lab.toml", "--force"]  # a --keep folder again
    if (oil := oil_datasheet(data, lab)) is not None:
        convert += ["--oil-nu40", f"{oil[0]:g}", "--oil-nu100", f"{oil[1]:g}"]
    if (lockup := lockup_calibration(data, lab)) is not None:
        convert += ["--lockup-min-oil-degc", f"{lockup:g}"]
    fit: list[str | Path] = ["fit-friction", data / "dyno_warmup.mf4", "--engine", work / "lab.toml", "--channels",
                             BENCH_MAP, "--write-engine", work / "engine.toml", "--json", work / "fit.json",
                             "--quiet", "--force"]
    return convert, fit


def make_engine(data: Path, work: Path, variant: str = "full") -> Setup:
    """engine.json -> engine file, then fit-friction on the dyno warm-up through the bench's channel map writing
    its readings in (``--write-engine``; on a bound too, marked there): the README's commands, as subprocesses.
    A thin ``variant`` then keeps only what such a file has (``thin_engine``)."""
    convert, fit_args = lab_commands(data, work)
    converted = _lab_cli(*convert)
    if converted.returncode != 0:
        raise SystemExit(f"bench_external: lab_engine failed: {converted.stderr.strip()}")
    fit = _cli(*fit_args)
    if not (work / "engine.toml").exists():
        raise SystemExit(f"bench_external: fit-friction failed: {fit.stderr.strip()}")
    result = json.loads((work / "fit.json").read_text())
    engine = work / "engine.toml" if variant == "full" else thin_engine(work / "engine.toml", variant)
    oil = oil_datasheet(data, json.loads((data / "engine.json").read_text()))
    notes = [] if oil else ["no oil datasheet found: the paper's SAE 5W40"]
    notes += [] if "--lockup-min-oil-degc" in convert else \
        ["no lock-up calibration found: a cold lock-up rule reads as tcc_inhibit"]
    notes.append(f"engine variant {variant}: {VARIANTS[variant]}")
    return Setup(engine, result, fit.returncode, oil, notes)


# What a thin engine file keeps: (table, key) pairs, a key of None keeping the whole table.
VARIANTS = {"full": "every reading fit-friction wrote and the lab's whole characterization",
            "ua-i": "the lab's characterization with i and UA only (no sigma of i, no UA operating point, no ridge "
                    "readings, no wall node)",
            "disp-fuel-ua": "[engine], [fuel] and [heat] ua_w_per_k only"}
UA_I_DROPPED = (("friction", "viscosity_exponent_sigma"), ("friction", "dyno_alternatives"),
                ("heat", "ua_fuel_g_per_s"), ("heat", "wall"))


def thin_engine(full: Path, variant: str) -> Path:
    """A deliberately thin copy of the full engine file: coverage measured with what a lab may hand over."""
    import tomlkit

    doc = tomlkit.parse(full.read_text())
    if variant == "ua-i":
        for table, key in UA_I_DROPPED:
            if key in doc.get(table, {}):
                del doc[table][key]
    elif variant == "disp-fuel-ua":
        ua = doc["heat"]["ua_w_per_k"]
        for table in [t for t in doc if t not in ("engine", "fuel")]:
            del doc[table]
        doc["heat"] = {"ua_w_per_k": ua}
    out = full.with_name(f"engine-{variant}.toml")
    out.write_text(f"# bench_external.py --engine-variant {variant}: {VARIANTS[variant]}\n" + tomlkit.dumps(doc))
    return out


def _truth_op(truth: dict) -> float:
    m = truth["mechanisms_one_at_a_time"]
    hot_g = truth["true_fuel_g"]["phase3"]
    return sum(m[k]["pct_of_phase3"] for k in OPERATING_POINT_PARTS if k in m) \
        + 100.0 * truth.get("driver_trace_difference_g", 0.0) / hot_g


def report_command(run: Path, engine: Path, out: Path, options: list[str]) -> list[str | Path]:
    """The README's third lab-workflow command: the report of one run with the engine file."""
    return ["report", run, "--engine", engine, "--out", out, "--quiet", "--force", *options]


def run_one(run: Path, engine: Path, work: Path, options: list[str]) -> dict:
    """Report and residual on one run, compared with its truth."""
    out = work / run.stem
    rep = _cli(*report_command(run, engine, out, options))
    res_json = work / f"{run.stem}.residual.json"
    res = _cli("residual", run, "--engine", engine, "--json", res_json, "--quiet", "--force", *options)
    truth = json.loads(run.with_name(run.stem + ".truth.json").read_text())
    row: dict = {"run": run.stem, "ambient_degC": truth.get("ambient_degC"), "effects_on": truth.get("effects_on", [])}
    if rep.returncode != 0:
        row["error"] = rep.stderr.strip().splitlines()[-1] if rep.stderr.strip() else f"exit {rep.returncode}"
        return row
    summary = json.loads((out / "summary.json").read_text())
    shares, intervals = summary["increase_pct"], summary["interval_pct"]
    levels = summary.get("interval_levels_pct") or {"95": intervals}
    m = truth["mechanisms_one_at_a_time"]
    rows = {}
    for key, parts in PAPER_ROWS.items():
        rows[key] = {"share": shares[key], "truth": sum(m[p]["pct_of_phase3"] for p in parts if p in m),
                     "interval": intervals[key]}
    rows["operating_points"] = {"share": shares["operating_points"], "truth": _truth_op(truth),
                                "interval": intervals["operating_points"]}
    for key, r in rows.items():
        r["levels"] = {lvl: iv[key] for lvl, iv in levels.items()}
        r["error"] = r["share"] - r["truth"]
        r["covered"] = r["interval"][0] <= r["truth"] <= r["interval"][1]
    joint = summary.get("joint_pct") or {}
    row |= {"rows": rows, "measured": shares["measured"], "model_total": shares["model_total"],
            "true_total": truth.get("true_extra_fuel_pct_of_phase3"), "joint": joint,
            "lacks": summary.get("interval_lacks_pct") or {}, "open": summary.get("interval_open_pct") or []}
    residual = json.loads(res_json.read_text()) if res_json.exists() else None
    if residual is None:
        row["residual_error"] = res.stderr.strip()
        return row
    present = {c for c, t in CANDIDATE_TRUTH.items() if t in row["effects_on"]}
    added = {e["name"] if isinstance(e, dict) else e for e in residual.get("added_effects", [])}
    effect_shares = {e.get("name"): e for e in residual.get("effects", []) if isinstance(e, dict)}
    found = {}
    for name in sorted(added):
        t = CANDIDATE_TRUTH.get(name) or BASE_RULES.get(name)
        e = effect_shares.get(name, {})
        found[name] = {"share": e.get("share_pct"), "truth": m.get(t, {}).get("pct_of_phase3") if t else None}
    row["residual"] = {"present": sorted(present), "added": sorted(added), "found": found,
                       "missed": sorted(present - added),
                       "false": sorted(a for a in added if a not in present and a not in BASE_RULES),
                       "absent": sorted(set(CANDIDATE_TRUTH) - present) + list(ABSENT_EVERYWHERE),
                       "rms_before": residual.get("rms_before_pct"), "rms_after": residual.get("rms_after_pct"),
                       "unexplained": residual.get("unexplained"), "absorbed": residual.get("absorbed_pct"),
                       "flagged": bool(residual.get("outside_library_flagged"))}
    row["residual"]["shares"] = {k: {"share": v, "truth": rows[k]["truth"], "error": v - rows[k]["truth"]}
                                  for k, v in residual.get("shares_under_reading_pct", {}).items() if k in rows}
    return row


def paper_rows_met(row: dict, tolerance_pt: float = 1.0) -> tuple[int, int]:
    """Issue 22's first bar: a paper effect's share within ``tolerance_pt`` of its truth, or in a pair the
    report calls not separable whose joint interval holds the pair's truth. (met, cases)."""
    met = 0
    for name in PAPER_ROWS:
        r = row["rows"][name]
        ok = abs(r["error"]) <= tolerance_pt
        for pair, j in (row.get("joint") or {}).items():
            parts = pair.split("+")
            if name in parts and not j.get("separable", True):
                truth = sum(row["rows"][p]["truth"] for p in parts)
                ok = ok or j["interval"][0] <= truth <= j["interval"][1]
        met += ok
    return met, len(PAPER_ROWS)


def _fmt_row(name: str, r: dict) -> str:
    lo, hi = r["interval"]
    return (f"  {name:18s} {r['share']:+6.2f}  truth {r['truth']:+6.2f}  err {r['error']:+6.2f}  "
            f"[{lo:+6.2f}, {hi:+6.2f}]  {'holds' if r['covered'] else 'MISSES'}")


def calibration(results: list[dict]) -> dict[str, dict]:
    """Nominal level -> observed coverage of the truth over share x run cases, and each share's mean width."""
    out: dict[str, dict] = {}
    rows = [(name, r) for row in results if "rows" in row for name, r in row["rows"].items()]
    for level in sorted({lvl for _, r in rows for lvl in r["levels"]}, key=float):
        held = [r["levels"][level][0] <= r["truth"] <= r["levels"][level][1] for _, r in rows if level in r["levels"]]
        widths: dict[str, list[float]] = {}
        for name, r in rows:
            if level in r["levels"]:
                widths.setdefault(name, []).append(r["levels"][level][1] - r["levels"][level][0])
        out[level] = {"held": f"{sum(held)}/{len(held)}", "fraction": sum(held) / len(held) if held else float("nan"),
                      "mean_width_pt": {k: sum(v) / len(v) for k, v in widths.items()}}
    return out


def interval_summary(results: list[dict]) -> dict:
    """Issue 30's figures, printed after the summary line: the calibration table and the paper shares
    within 0.5 / 1 pt of their truth."""
    within = [abs(r["error"]) for row in results if "rows" in row for k, r in row["rows"].items() if k in PAPER_ROWS]
    out = {"paper_shares_within_0.5_1pt": f"{sum(e <= 0.5 for e in within)}/{sum(e <= 1.0 for e in within)}"
                                          f"/{len(within)}", "calibration": calibration(results)}
    print_calibration(out["calibration"])
    print(f"paper shares within 0.5 / 1 pt of their truth: {out['paper_shares_within_0.5_1pt']}")
    return out


def print_calibration(table: dict[str, dict]) -> None:
    """The calibration table: nominal level against observed coverage, and the mean width of each share."""
    names = next(iter(table.values()))["mean_width_pt"] if table else {}
    print("calibration: nominal %  held (observed)  mean width pt: " + "  ".join(f"{k[:17]:>17s}" for k in names))
    for level, t in table.items():
        print(f"  {level:>6s} %  {t['held']:>7s} ({t['fraction'] * 100:5.1f} %)                "
              + "  ".join(f"{t['mean_width_pt'].get(k, float('nan')):17.2f}" for k in names))


def widths_by_term(runs: list[Path], engine: Path, results: list[dict]) -> dict[str, dict[str, float]]:
    """Each term of the 95 % intervals -> its mean cost in width over the runs, per share, pt (printed)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_intervals import print_terms

    from postproc.config import AnalysisConfig
    from postproc.results.derive import width_terms
    from postproc.run import analyse

    terms = []
    for run in runs:
        o = analyse(run, AnalysisConfig(engine_path=engine))
        terms.append(width_terms(o.analysis, o.derived))
    widths = calibration(results)["95"]["mean_width_pt"]
    print_terms(terms, widths)
    names = list(dict.fromkeys(t for r in terms for t in r))
    return {name: {k: sum(r.get(name, {}).get(k, 0.0) for r in terms) / len(terms) for k in widths} for name in names}


def print_report(setup: Setup, results: list[dict], options: list[str]) -> dict:
    f = setup.fit
    print(f"engine: {setup.engine.name} (oil datasheet {setup.oil or 'none'}); fit-friction exit {setup.fit_rc}: "
          f"i = {f['viscosity_exponent']:.3f} +- {f['viscosity_exponent_sigma']:.3f}, UA = {f['ua_w_per_k']:.0f} +- "
          f"{f['ua_sigma_w_per_k']:.0f} W/K (walls: {f['wall_channel']})")
    print(f"options: {' '.join(options) or '(defaults)'}")
    for note in setup.notes:
        print(f"note: {note}")
    errors, covered, cases, op_errors = [], 0, 0, []
    present_n = found_n = false_n = absent_n = shares_ok = shares_n = thirds_ok = thirds_n = flagged_n = 0
    rows_met = rows_cases = 0
    for row in results:
        print(f"{row['run']} ({row['ambient_degC']} degC; effects: {', '.join(row['effects_on']) or 'none'})")
        if "error" in row:
            print(f"  report failed: {row['error']}")
            continue
        print(f"  measured {row['measured']:+.2f} (truth {row['true_total']:+.2f}), "
              f"model total {row['model_total']:+.2f}")
        for name, r in row["rows"].items():
            print(_fmt_row(name, r))
            (op_errors if name == "operating_points" else errors).append(abs(r["error"]))
            covered += r["covered"]
            cases += 1
        for name, j in (row.get("joint") or {}).items():
            truth = sum(row["rows"][p]["truth"] for p in name.split("+"))
            lo, hi = j["interval"]
            print(f"  joint {name}: {j['share']:+.2f} truth {truth:+.2f} [{lo:+.2f}, {hi:+.2f}] "
                  f"{'holds' if lo <= truth <= hi else 'MISSES'}; {j['note']}")
        for lack, costs in (row.get("lacks") or {}).items():
            print(f"  lacks {lack}: " + (", ".join(f"{k} {v:+.2f} pt" for k, v in costs.items()) or "costs nothing"))
        for left in row.get("open") or []:
            print(f"  open {left['open']}: " + ", ".join(f"{k} {v:+.2f} pt" for k, v in left["width_pt"].items())
                  + f" (settled by {left['settled_by'] or 'no measurement'})")
        met, n = paper_rows_met(row)
        rows_met, rows_cases = rows_met + met, rows_cases + n
        res = row.get("residual")
        if res is None:
            print(f"  residual failed: {row.get('residual_error')}")
            continue
        found_txt = ", ".join(f"{k} {v['share']:+.2f} (truth {v['truth']:+.2f})" if v["share"] is not None and
                              v["truth"] is not None else k for k, v in res["found"].items()) or "nothing"
        print(f"  residual: RMS {res['rms_before']:.2f} -> {res['rms_after']:.2f} pt; added {found_txt}; "
              f"missed {', '.join(res['missed']) or '-'}; false {', '.join(res['false']) or '-'}; readings took "
              f"{res['absorbed'] or 0.0:+.2f} pt{'; FLAGGED: an effect outside the library' if res['flagged'] else ''}")
        if res["added"]:
            print("  the model's reading fitted with them: " + ", ".join(
                f"{k} {v['share']:+.2f} (err {v['error']:+.2f})" for k, v in res["shares"].items()))
        found_err = [(v["share"], v["truth"]) for k, v in res["found"].items()
                     if k in res["present"] and v["share"] is not None and v["truth"] is not None]
        shares_ok += sum(abs(s - t) <= max(1.0, 0.25 * abs(t)) for s, t in found_err)
        shares_n += len(found_err)
        if set(res["present"]) and set(res["present"]) <= set(res["added"]):
            thirds_n += 1
            thirds_ok += res["rms_after"] <= res["rms_before"] / 3.0
        present_n += len(res["present"])
        found_n += len(set(res["present"]) & set(res["added"]))
        false_n += len(res["false"])
        absent_n += len(res["absent"])
        flagged_n += res["flagged"]
    summary = {"worst_abs_error_pt": max(errors, default=float("nan")),
               "mean_abs_error_pt": sum(errors) / len(errors) if errors else float("nan"),
               "worst_operating_points_error_pt": max(op_errors, default=float("nan")),
               "paper_rows_met": f"{rows_met}/{rows_cases}",
               "coverage": f"{covered}/{cases}", "coverage_fraction": covered / cases if cases else float("nan"),
               "found": f"{found_n}/{present_n}", "false_adds": f"{false_n}/{absent_n}",
               "found_shares_within_1pt_or_25pct": f"{shares_ok}/{shares_n}",
               "rms_to_a_third_where_all_found": f"{thirds_ok}/{thirds_n}",
               "flagged_outside_library": f"{flagged_n}/{len(results)}"}
    print(f"summary: worst |share - truth| {summary['worst_abs_error_pt']:.2f} pt (paper effects; mean "
          f"{summary['mean_abs_error_pt']:.2f}), operating points {summary['worst_operating_points_error_pt']:.2f} pt; "
          f"within 1 pt or not separable with the joint interval holding the truth {rows_met}/{rows_cases}; "
          f"intervals hold the truth {covered}/{cases}; effects found {found_n}/{present_n}; "
          f"false adds {false_n}/{absent_n}; found shares within 1 pt or 25 % {shares_ok}/{shares_n}; "
          f"RMS to a third where all present were found {thirds_ok}/{thirds_n}; flagged as holding an effect outside "
          f"the library {flagged_n}/{len(results)}")
    return summary


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options = argv[argv.index("--") + 1:] if "--" in argv else []
    own = argv[:argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", help="comma-separated run names (default: every ext_NN.mf4)")
    p.add_argument("--json", type=Path, help="write the results as JSON")
    p.add_argument("--keep", type=Path, help="keep the engine file, reports and residual JSON here")
    p.add_argument("--engine-variant", choices=sorted(VARIANTS), default="full",
                   help="full (default), or a deliberately thin engine file: ua-i (i and UA only), disp-fuel-ua "
                        "(displacement, fuel and UA only)")
    p.add_argument("--widths-by-term", action="store_true", help="what each term of the 95 %% intervals costs")
    args = p.parse_args(own)
    data = data_dir()
    if not (data / "engine.json").exists():
        print(f"bench_external: no external data at {data} (set {ENV})", file=sys.stderr)
        return 5
    runs = sorted(data.glob("ext_*.mf4"))
    if args.runs:
        wanted = args.runs.split(",")
        runs = [r for r in runs if r.stem in wanted]
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        setup = make_engine(data, work, args.engine_variant)
        results = [run_one(run, setup.engine, work, options) for run in runs]
        summary = print_report(setup, results, options)
        summary |= interval_summary(results)
        if args.widths_by_term:
            summary["widths_by_term_pt"] = widths_by_term(runs, setup.engine, results)
    if args.json:
        args.json.write_text(json.dumps({"fit": setup.fit, "engine_variant": args.engine_variant,
                                         "options": options, "runs": results,
                                         "summary": summary}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
