"""The residual loop on the simulator's matrix: gearbox oil drag x alternator x enrichment x ambient, and an
effect outside the library; found / missed / false / flagged, and the flag's bars calibrated.

    python benchmarks/bench_residual_matrix.py [--seeds 1,2,3] [--ambients -7,10,25] [--keep DIR] [--workers 1]
        [--engine-variant full|ua-i|disp-fuel-ua]

Every combination of ``gearbox_oil_drag``, ``alternator_recharge`` and ``cold_enrichment`` (none included)
and ``post_injection`` alone (outside the library: no candidate describes it, no signal shows it) on FTP-75s
(``daq simulate --effects``), analysed as ``postproc residual`` does. Per run: what was added, missed and
falsely added, drag named not separable with a joint interval holding the pair's truth, and whether the loop
flags an effect outside the library. The runs without an effect outside the library are the calibration of
the flag's bars (``thresholds.MAX_DRIFT``, ``thresholds.MAX_MOVE``): their largest drift and the
readings' move (in units of Table 1's 95 % half-widths) and the catalyst-heating window's statistic
(``thresholds.MAX_WINDOW``, residual/window.py) are printed beside the bars, and what would be flagged if
Table 1's half-widths halved (the move doubles). ``--keep DIR``
keeps (and reuses) the simulated runs. ``--engine-variant`` analyses them with a thin copy of the simulator's
own engine file, made as ``bench_external.py --engine-variant`` makes the lab's (``bench_external.thin_engine``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing
import sys
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

LIBRARY_EFFECTS = ("cold_enrichment", "alternator_recharge", "gearbox_oil_drag")
OUTSIDE = "post_injection"
WINDOW_ONLY = "its gain came from the window"  # residual/loop.py's reason for a look-alike it withdraws
TRUTH_ROWS = ("lubricant", "catalyst_ignition", "catalyst_evvt", "engine_hardware", "operating_points")


def combos() -> list[tuple[str, ...]]:
    on_off = itertools.product((False, True), repeat=len(LIBRARY_EFFECTS))
    return [tuple(e for e, on in zip(LIBRARY_EFFECTS, flags) if on) for flags in on_off] + [(OUTSIDE,)]


def engine_file(folder: Path, variant: str) -> Path | None:
    """The simulator's own engine file (None: ``analyse``'s default) or a thin copy of it in ``folder``."""
    if variant == "full":
        return None
    from bench_external import thin_engine

    from postproc.engine_file import DEFAULT_ENGINE

    full = folder / "engine.toml"
    full.write_text(DEFAULT_ENGINE.read_text())
    return thin_engine(full, variant)


def one(folder: Path, seed: int, ambient: float, effects: tuple[str, ...], engine: Path | None = None) -> dict:
    """Simulate (unless kept), analyse (with ``engine``, else the simulator's file), compare with the truth."""
    warnings.filterwarnings("ignore")
    from daq.sim.output import write_run
    from daq.sim.simulator import SimConfig, simulate
    from postproc.config import AnalysisConfig
    from postproc.run import analyse

    path = folder / f"n_s{seed}_{ambient:g}_{'+'.join(effects) or 'none'}.mcap"
    truth_path = path.with_name(path.stem + ".truth.json")
    if not truth_path.exists():
        write_run(simulate(SimConfig(ambient_degc=ambient, seed=seed, effects=effects)), path)
    truth = json.loads(truth_path.read_text())["share_pct"]
    r = analyse(path, AnalysisConfig(engine_path=engine)).residual
    s = r.summary()
    present = {e for e in effects if e != OUTSIDE}
    added = set(s["added_effects"])
    named = {e["name"]: e for e in s["effects"]}
    joint_holds = {}
    for name, e in named.items():
        if "joint_interval_pct" in e and name in present:
            partner = e["not_separable_from"]
            pair_truth = truth.get(name, 0.0) + truth.get(partner, 0.0)
            joint_holds[name] = e["joint_interval_pct"][0] <= pair_truth <= e["joint_interval_pct"][1]
    return {"seed": seed, "ambient": ambient, "effects": list(effects), "added": sorted(added),
            "missed": sorted(present - added), "false": sorted(added - present), "joint_holds": joint_holds,
            "narrow_false": sorted(n for n in added - present if named[n].get("separable", True)),
            "false_intervals": {n: _false_entry(named[n]) for n in added - present},
            "lookalike": {n: e["window_shape"]["statistic"] for n, e in named.items() if "window_shape" in e},
            "withdrawn_by_window": sorted(n for n, c in s["candidates"].items()
                                          if c["status"] == "not added" and WINDOW_ONLY in c["reason"]),
            "shares": {n: (named[n]["share_pct"], truth.get(n), named[n].get("share_interval_pct"))
                       for n in added & present},
            "flagged": s["outside_library_flagged"], "unexplained": s["unexplained"], "drift": s["drift"],
            "absorbed": s["absorbed_pct"], "move": s["absorbed_move"],
            "window": s["window_statistic"], "window_pct": s["window_pct"], "outside_truth": truth.get(OUTSIDE, 0.0)}


def _false_entry(e: dict) -> dict:
    """A false add's share, interval and pair; ``held``: its interval holds 0 or it is named not separable from the
    effect outside the library (the catalyst-heating window's probe), so no narrow number is put down to it."""
    lo, hi = e.get("share_interval_pct", (e["share_pct"], e["share_pct"]))
    partner = e.get("not_separable_from")
    return {"share": e["share_pct"], "interval": [lo, hi], "partner": partner, "joint": e.get("joint_interval_pct"),
            "held": lo <= 0.0 <= hi or (partner is not None and "outside the library" in partner)}


def _line(row: dict) -> str:
    shares = ", ".join(f"{n} {v[0]:+.2f} (truth {v[1]:+.2f}" + (f", [{v[2][0]:+.2f}, {v[2][1]:+.2f}]" if v[2] else "")
                       + ")" for n, v in row["shares"].items())
    return (f"s{row['seed']} {row['ambient']:+4.0f} {'+'.join(row['effects']) or 'none':55s} added {shares or '-'}; "
            f"missed {','.join(row['missed']) or '-'}; false {_falses(row) or '-'}; "
            f"drift {row['drift']:.2f}, absorbed {row['absorbed']:+.2f}, window {row['window'] or 0:.1f}"
            f"{' FLAGGED' if row['flagged'] else ''}")


def _falses(row: dict) -> str:
    return ", ".join(f"{n} {v['share']:+.2f} [{v['interval'][0]:+.2f}, {v['interval'][1]:+.2f}]"
                     + (f" with {v['partner']}" if v["partner"] else "") for n, v in row["false_intervals"].items())


def summarise(rows: list[dict]) -> dict:
    from postproc.residual.thresholds import MAX_DRIFT, MAX_LOOKALIKE, MAX_MOVE, MAX_WINDOW

    without = [r for r in rows if OUTSIDE not in r["effects"]]
    outside = [r for r in rows if OUTSIDE in r["effects"]]
    present = sum(len(set(r["effects"]) - {OUTSIDE}) for r in rows)
    found = sum(len(set(r["effects"]) & set(r["added"])) for r in rows)
    drag = [r for r in rows if "gearbox_oil_drag" in r["effects"]]
    held = sum(all(v["held"] for v in r["false_intervals"].values()) for r in outside)
    drag_ok = sum("gearbox_oil_drag" in r["added"] or r["joint_holds"].get("gearbox_oil_drag", False) for r in drag)
    return {"found": f"{found}/{present}", "false": sum(len(r["false"]) for r in rows),
            "false_with_outside": sum(len(r["false"]) for r in outside),
            "narrow_false_with_outside": sum(len(r["narrow_false"]) for r in outside),
            "outside_runs_false_adds_held": f"{held}/{len(outside)}",
            "drag_interval_holds_truth": f"{sum(_holds(r, 'gearbox_oil_drag') for r in drag)}/{len(drag)}",
            "drag_found_or_not_separable": f"{drag_ok}/{len(drag)}",
            "flagged_outside": f"{sum(r['flagged'] for r in outside)}/{len(outside)}",
            "flagged_without": f"{sum(r['flagged'] for r in without)}/{len(without)}",
            "max_drift_without": max(r["drift"] for r in without), "bar_drift": MAX_DRIFT,
            "max_abs_absorbed_without": max(abs(r["absorbed"]) for r in without),
            "max_move_without": max(r["move"] for r in without), "bar_move": MAX_MOVE,
            "flagged_without_if_widths_halved": sum(r["flagged"] or 2.0 * r["move"] > MAX_MOVE for r in without),
            "flagged_outside_if_widths_halved": sum(r["flagged"] or 2.0 * r["move"] > MAX_MOVE for r in outside),
            "max_window_without": max(r["window"] or 0.0 for r in without),
            "max_lookalike_without": max((v for r in without for v in r["lookalike"].values()), default=0.0),
            "bar_lookalike": MAX_LOOKALIKE,
            "withdrawn_by_window_with_outside": sum(len(r["withdrawn_by_window"]) for r in outside),
            "withdrawn_by_window_without": sum(len(r["withdrawn_by_window"]) for r in without),
            "min_window_outside": min(r["window"] or 0.0 for r in outside), "bar_window": MAX_WINDOW,
            "outside_truth_pt": [round(r["outside_truth"], 2) for r in outside]}


def _holds(row: dict, name: str) -> bool:
    """The found share's interval holds its truth, or the pair's joint interval holds the pair's."""
    if row["joint_holds"].get(name):
        return True
    share = row["shares"].get(name)
    return bool(share and share[2] and share[2][0] <= share[1] <= share[2][1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1,2,3")
    p.add_argument("--ambients", default="-7,10,25")
    p.add_argument("--keep", type=Path, help="keep (and reuse) the simulated runs here")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--json", type=Path, help="write every run's row and the summary")
    p.add_argument("--engine-variant", choices=("full", "ua-i", "disp-fuel-ua"), default="full",
                   help="analyse with the simulator's engine file or a thin copy (as bench_external.py's)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        engine = engine_file(Path(tmp), args.engine_variant)
        jobs = [(folder, int(s), float(t), c, engine) for s in args.seeds.split(",")
                for t in args.ambients.split(",") for c in combos()]
        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("fork")) as pool:
            rows = []
            for row in pool.map(one, *zip(*jobs)):
                print(_line(row), flush=True)
                rows.append(row)
    summary = summarise(rows)
    print(f"summary ({args.engine_variant}): " + "; ".join(f"{k} {v}" for k, v in summary.items()))
    if args.json:
        args.json.write_text(json.dumps({"runs": rows, "summary": summary, "engine_variant": args.engine_variant},
                                        indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
