"""Session fixtures of the residual loop's tests: the simulated matrix (``tests.helpers.residual_matrix``), run once."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from tests.helpers.residual_matrix import BESIDE, build

from postproc.run import analyse
from postproc.residual.facts import LoopFacts
from postproc.results.analysis import Outcome
from postproc.results.derive import loop_facts


@pytest.fixture(scope="session")
def matrix(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], dict]:
    return build(tmp_path_factory.mktemp("residual_runs"))


@pytest.fixture(scope="session")
def matrix_analysis(matrix) -> Callable[[str, str], Outcome]:
    """The Outcome of one run of the matrix, in this process (cached)."""
    cache: dict[tuple[str, str], Outcome] = {}

    def get(config: str, effect: str) -> Outcome:
        if (config, effect) not in cache:
            cache[(config, effect)] = analyse(matrix[(config, effect)]["path"])
        return cache[(config, effect)]

    return get


@pytest.fixture(scope="session")
def matrix_facts(matrix_analysis) -> Callable[[str, str], LoopFacts]:
    """What the residual loop reads of one run of the matrix (``results.derive.loop_facts``)."""
    def get(config: str, effect: str) -> LoopFacts:
        o = matrix_analysis(config, effect)
        return loop_facts(o.analysis, o.derived)

    return get


def _beside_run(path, seed: int, ambient_degc: float, effects: tuple[str, ...]) -> dict:
    from daq.sim.output import write_run
    from daq.sim.simulator import SimConfig, simulate
    from postproc.run import analyse

    run = simulate(SimConfig(ambient_degc=ambient_degc, seed=seed, effects=effects))
    write_run(run, path)
    return {"path": path, "loop": analyse(path).residual.summary(), "truth": run.truth["share_pct"]}


@pytest.fixture(scope="session")
def beside(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    """name -> {"path", "loop": summary.json's residual entry, "truth": the true shares}, two at a time."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    folder = tmp_path_factory.mktemp("residual_beside")
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = {k: pool.submit(_beside_run, folder / f"{k}.mcap", *v) for k, v in BESIDE.items()}
        return {k: f.result() for k, f in futures.items()}
