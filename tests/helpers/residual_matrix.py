"""The residual loop's test matrix: every optional effect of the simulated vehicle alone, none, and the
one outside the library, on a base run, a second seed and a second ambient.

18 FTP-75 runs at ~3-5 s each (simulate, write, analyse, close the loop), two at a time: the
workers return plain dicts (the loop's summary and the simulator's truth), and the run files
stay for the tests that need an Analysis in the test process.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CONFIGS = {"seed1_25C": (1, 25.0), "seed2_25C": (2, 25.0), "seed1_10C": (1, 10.0)}
IN_LIBRARY = ("cold_enrichment", "alternator_recharge", "tcc_inhibit", "raised_idle")
OUTSIDE = "exhaust_heater"
EFFECTS = ("none",) + IN_LIBRARY + (OUTSIDE,)
# Gearbox oil drag beside the two effects with direct evidence, and the simulator's late post-injection (outside
# the library; tests/residual/test_residual_beside.py); the full matrix is benchmarks/bench_residual_matrix.py.
BESIDE = {"drag_alternator_10C": (1, 10.0, ("alternator_recharge", "gearbox_oil_drag")),
          "drag_enrichment_-7C": (1, -7.0, ("cold_enrichment", "gearbox_oil_drag")),
          "post_injection_10C": (1, 10.0, ("post_injection",)),
          "post_injection_-7C": (1, -7.0, ("post_injection",)),
          "post_injection_25C": (1, 25.0, ("post_injection",)),  # drag takes part of its fuel: withdrawn
          "post_injection_25C_seed2": (2, 25.0, ("post_injection",))}  # drag held outside the window: named with it


def one_run(path: Path, seed: int, ambient_degc: float, effect: str) -> dict:
    from daq.sim.output import write_run
    from daq.sim.simulator import SimConfig, simulate
    from postproc.run import analyse

    run = simulate(SimConfig(ambient_degc=ambient_degc, seed=seed, effects=() if effect == "none" else (effect,)))
    write_run(run, path)
    return {"path": path, "loop": analyse(path).residual.summary(), "truth": run.truth["share_pct"]}


def build(folder: Path) -> dict[tuple[str, str], dict]:
    """(config, effect) -> {"path", "loop": summary.json's residual entry, "truth": the true shares}."""
    jobs = {(c, e): (folder / f"{c}_{e}.mcap", *CONFIGS[c], e) for c in CONFIGS for e in EFFECTS}
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = {key: pool.submit(one_run, *args) for key, args in jobs.items()}
        return {key: f.result() for key, f in futures.items()}
