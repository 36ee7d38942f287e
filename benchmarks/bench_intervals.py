"""The intervals' calibration on the simulator: nominal 50, 80 and 95 % against how often they hold its truth.

    python benchmarks/bench_intervals.py [--ambients -7,10,25] [--seeds 1,2] [--keep DIR]

Each (ambient, seed) is one FTP-75 of ``daq simulate`` analysed with its own engine file; every share's
interval at each nominal level (summary.json ``interval_levels_pct``) is set against the simulator's
truth (NAME.truth.json ``share_pct``). Prints, per level, the share x run cases held and each share's
mean width (pt). Exit 0 whatever the numbers (it measures).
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
from postproc.results.intervals import KEYS
from postproc.run import analyse


def cases(path: Path) -> dict[str, dict[str, tuple[float, float, float]]]:
    """Level -> share -> (lo, hi, truth) for one run."""
    o = analyse(path, AnalysisConfig())
    truth = json.loads(testsheet.truth_path(path).read_text())["share_pct"]
    return {level: {k: (iv[k][0], iv[k][1], truth[k]) for k in KEYS}
            for level, iv in o.derived.interval_levels_pct.items()}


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
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        results = []
        for ambient in (float(a) for a in args.ambients.split(",")):
            for seed in (int(s) for s in args.seeds.split(",")):
                path = root / f"ftp75_{ambient:g}C_seed{seed}.mcap"
                if not path.exists():
                    write_run(simulate(SimConfig(ambient_degc=ambient, seed=seed)), path)
                results.append(cases(path))
    t = table(results)
    print(f"simulator, {len(results)} runs (ambients {args.ambients} degC, seeds {args.seeds})")
    print("nominal %  held (observed)   mean width pt: " + "  ".join(f"{k[:17]:>17s}" for k in KEYS))
    for level, row in t.items():
        print(f"  {level:>6s} %  {row['held']:>6s} ({row['fraction'] * 100:5.1f} %)             "
              + "  ".join(f"{row['mean_width_pt'][k]:17.2f}" for k in KEYS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
