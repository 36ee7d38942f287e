"""The intervals' calibration on the simulator: nominal 50, 80 and 95 % against how often they hold its truth.

    python benchmarks/bench_intervals.py [--ambients -7,10,25] [--seeds 1,2] [--keep DIR] [--widths-by-term]

Each (ambient, seed) is one FTP-75 of ``daq simulate`` analysed with its own engine file; every share's
interval at each nominal level (summary.json ``interval_levels_pct``) is set against the simulator's
truth (NAME.truth.json ``share_pct``). Prints, per level, the share x run cases held and each share's
mean width (pt); with ``--widths-by-term`` also what each term of the 95 % intervals costs in width
(results/derive.py ``width_terms``: the width with it less the width without it; the terms add in
quadrature, so the costs sum to less than the width). Exit 0 whatever the numbers (it measures).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from coldphase import testsheet
from daq.sim.output import write_run
from daq.sim.simulator import SimConfig, simulate
from postproc.config import AnalysisConfig
from postproc.results.derive import width_terms
from postproc.results.intervals import KEYS
from postproc.run import analyse


def cases(path: Path, terms: list[dict[str, dict[str, float]]] | None = None
          ) -> dict[str, dict[str, tuple[float, float, float]]]:
    """Level -> share -> (lo, hi, truth) for one run; ``terms``: the run's width terms appended to it."""
    o = analyse(path, AnalysisConfig())
    truth = json.loads(testsheet.truth_path(path).read_text())["share_pct"]
    if terms is not None:
        terms.append(width_terms(o.analysis, o.derived))
    return {level: {k: (iv[k][0], iv[k][1], truth[k]) for k in KEYS}
            for level, iv in o.derived.interval_levels_pct.items()}


def print_terms(runs: list[dict[str, dict[str, float]]], widths: dict[str, float]) -> None:
    """Each term's mean cost in width over the runs, pt, per share, under the mean 95 % widths."""
    names = list(dict.fromkeys(t for r in runs for t in r))
    print("95 % width by term (pt of width it costs, mean over runs): " + "  ".join(f"{k[:17]:>17s}" for k in KEYS))
    print(f"  {'width':36s}" + "".join(f"  {widths[k]:17.2f}" for k in KEYS))
    for name in names:
        print(f"  {name[:36]:36s}" + "".join(
            f"  {sum(r.get(name, {}).get(k, 0.0) for r in runs) / len(runs):17.2f}" for k in KEYS))


def table(results: list[dict[str, dict[str, tuple[float, float, float]]]]) -> dict[str, dict]:
    """Level -> held (n/N), its fraction and each share's mean width."""
    out = {}
    for level in results[0]:
        rows = [(k, lo, hi, t) for r in results for k, (lo, hi, t) in r[level].items()]
        held = sum(lo <= t <= hi for _, lo, hi, t in rows)
        out[level] = {"held": f"{held}/{len(rows)}", "fraction": held / len(rows),
                      "mean_width_pt": {k: sum(hi - lo for kk, lo, hi, _ in rows if kk == k) / len(results)
                                        for k in KEYS}}
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ambients", default="-7,10,25", help="degC, comma-separated")
    p.add_argument("--seeds", default="1,2", help="comma-separated")
    p.add_argument("--keep", type=Path, help="keep the simulated runs here (and reuse them)")
    p.add_argument("--widths-by-term", action="store_true", help="what each term of the 95 %% intervals costs")
    args = p.parse_args(argv)
    terms: list[dict[str, dict[str, float]]] | None = [] if args.widths_by_term else None
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        results = []
        for ambient in (float(a) for a in args.ambients.split(",")):
            for seed in (int(s) for s in args.seeds.split(",")):
                path = root / f"ftp75_{ambient:g}C_seed{seed}.mcap"
                if not path.exists():
                    write_run(simulate(SimConfig(ambient_degc=ambient, seed=seed)), path)
                results.append(cases(path, terms))
    t = table(results)
    print(f"simulator, {len(results)} runs (ambients {args.ambients} degC, seeds {args.seeds})")
    print("nominal %  held (observed)   mean width pt: " + "  ".join(f"{k[:17]:>17s}" for k in KEYS))
    for level, row in t.items():
        print(f"  {level:>6s} %  {row['held']:>6s} ({row['fraction'] * 100:5.1f} %)             "
              + "  ".join(f"{row['mean_width_pt'][k]:17.2f}" for k in KEYS))
    if terms:
        print_terms(terms, t["95"]["mean_width_pt"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
