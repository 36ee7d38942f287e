"""Property: whatever damage a file other tools wrote has (cut, flipped bits, block links pointed elsewhere,
counts set huge), each reader (MCAP, MF4, MDF 3) gives a RunData or a one-line user error within 10 s:
never another exception, never a crash of its process, never a hang.

Every read runs in a child process with a time and memory limit (tests/helpers/fuzzing.py). CI draws a
few dozen mutations per reader; benchmarks/fuzz_readers.py runs 10,000 per reader. Mutations that
found a bug are kept below (``REGRESSIONS``) as (file, kind, seed), each one regenerating the same bytes.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.helpers.fuzzing import KINDS, READERS, ReaderChild, corpus_for, mutate

EXAMPLES = 12  # per reader in CI (~1 s each on a loaded machine, most of it asammdf)

# (corpus file, kind, seed) of mutations that once made a reader fail: each is a fixed test.
REGRESSIONS: list[tuple[str, str, int]] = [
    ("asammdf410_own_timebases.mf4", "count", 462),  # record size 2^31-1: 51 s in asammdf, now refused at once
    ("asammdf410_own_timebases.mf4", "count", 9294),  # 2^64-1 records: 4-12 s in asammdf, now cut to the stored 150
]


@pytest.fixture(scope="module")
def child() -> Iterator[ReaderChild]:
    with ReaderChild() as reader:
        yield reader


def _check(child: ReaderChild, source: Path, kind: str, seed: int, scratch: Path) -> None:
    target = scratch / f"mutated{source.suffix}"
    target.write_bytes(mutate(source.read_bytes(), source.suffix, kind, seed))
    outcome = child.read(target)
    assert outcome.status in ("read", "refused"), (source.name, kind, seed, outcome)


def test_mutations_are_deterministic_and_damage_the_file(foreign_small):
    source = foreign_small[0].path
    data = source.read_bytes()
    for kind in KINDS:
        assert mutate(data, source.suffix, kind, 3) == mutate(data, source.suffix, kind, 3)
        assert mutate(data, source.suffix, kind, 3) != data, kind


@pytest.mark.parametrize("reader", sorted(READERS))
def test_a_damaged_foreign_file_is_read_or_refused_in_one_line(reader, foreign_small, child, tmp_path_factory):
    files = corpus_for(reader, [f.path for f in foreign_small])
    assert files, f"no {reader} file in the corpus"
    scratch = tmp_path_factory.mktemp(f"fuzz_{reader}")

    @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(st.sampled_from(files), st.sampled_from(KINDS), st.integers(0, 2**32))
    def damaged(source: Path, kind: str, seed: int) -> None:
        _check(child, source, kind, seed, scratch)

    damaged()


@pytest.mark.parametrize("name, kind, seed", REGRESSIONS)
def test_mutations_that_found_a_bug_stay_fixed(name, kind, seed, foreign_small, child, tmp_path):
    source = next(f.path for f in foreign_small if f.name == name)
    _check(child, source, kind, seed, tmp_path)
