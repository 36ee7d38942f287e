"""Decoded signals on one time base, handed on in row blocks: what CSV, Parquet and a rastered MF4 take.

The blocks are gathered per source as decoded columns (8 bytes a value, the raw frames are
not kept), then the table is built and written a block of rows at a time: the whole table of
an hour on the union of every source's times would be ~1 GB of floats, never in memory here.

The time base is a raster (``--raster 100ms``) or, as recorded, the union of every source's
sample times. At each time a signal takes its latest sample at or before it (a zero-order
hold, what a logger shows; no value is invented between samples), empty before its first
sample and across a silence longer than ``HOLD_LIMIT_S`` (key-off, a recorder gap), so a
stale value is never carried over a soak. A value-to-text channel (an MF4's gear "P"/"R"/"N"/"D")
gives its number and, in the next column (``NAME_text``), its text.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from daq.export.blocks import Block, text_name

HOLD_LIMIT_S = 2.0  # as postproc's decode GAP_S: a longer silence is a gap, not a slow signal
ROWS_PER_BLOCK = 200_000


@dataclass
class Gathered:
    """One source's samples, concatenated once at the end."""

    names: list[str]
    units: list[str]
    times: list[np.ndarray] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)
    exact: list[dict[str, np.ndarray]] = field(default_factory=list)
    texts: list[dict[str, np.ndarray]] = field(default_factory=list)

    def close(self) -> tuple[np.ndarray, np.ndarray, dict[int, np.ndarray], dict[int, np.ndarray]]:
        """Times, float64 values, and the integer columns every block kept exact and the texts every block
        has (each by column)."""
        time_ns = np.concatenate(self.times)
        values = np.concatenate(self.values)
        exact, texts = ({k: np.concatenate([e[name] for e in kept]) for k, name in enumerate(self.names)
                         if all(name in e for e in kept)} for kept in (self.exact, self.texts))
        self.times, self.values, self.exact, self.texts = [], [], [], []
        if time_ns.size > 1 and np.any(np.diff(time_ns) < 0):
            order = np.argsort(time_ns, kind="stable")
            time_ns, values = time_ns[order], values[order]
            exact, texts = ({k: column[order] for k, column in kept.items()} for kept in (exact, texts))
        return time_ns, values, exact, texts


@dataclass
class Table:
    """Sources in the order the run holds them; columns are (source, column) pairs."""

    sources: dict[str, tuple[np.ndarray, np.ndarray]]  # topic -> (time_ns, values)
    names: list[str]  # column names in table order
    units: list[str]
    columns: list[tuple[str, int]]  # column -> (topic, column in its source)
    exact: dict[tuple[str, int], np.ndarray] = field(default_factory=dict)  # ECU integers in their own type
    # Table column -> a text channel's texts (the column after its number's, named text_name()).
    texts: dict[int, np.ndarray] = field(default_factory=dict)

    def dtypes(self) -> list[np.dtype]:
        """Each column's type: a text's str, an ECU integer's own, else float64."""
        return [np.dtype(np.str_) if n in self.texts else self.exact[c].dtype if c in self.exact
                else np.dtype(np.float64) for n, c in enumerate(self.columns)]


def gather(blocks: Iterator[Block], order: list[str]) -> Table:
    """Every block's samples by source; columns follow ``order`` (the run's sources), a name once."""
    gathered: dict[str, Gathered] = {}
    for block in blocks:
        entry = gathered.setdefault(block.topic, Gathered(block.names, block.units))
        entry.times.append(block.time_ns)
        entry.values.append(block.values)
        entry.exact.append(block.exact)
        entry.texts.append(block.texts)
    table = Table({}, [], [], [])
    for topic in [t for t in order if t in gathered]:
        entry = gathered.pop(topic)
        time_ns, values, integers, texts = entry.close()
        table.sources[topic] = (time_ns, values)
        table.exact.update({(topic, k): column for k, column in integers.items()})
        for k, (name, unit) in enumerate(zip(entry.names, entry.units)):
            if name in table.names and topic.startswith("/vehicle/"):  # two messages' signal (a car's "CheckSum")
                name = f"{topic.rsplit('/', 1)[1]}.{name}"
            if name not in table.names:  # a CAN signal wins over a physical channel of the same name (as postproc)
                _add_column(table, (topic, k), name, unit)
                if k in texts:
                    table.texts[len(table.columns)] = texts[k]
                    _add_column(table, (topic, k), text_name(name), "")
    return table


def _add_column(table: Table, column: tuple[str, int], name: str, unit: str) -> None:
    table.names.append(name)
    table.units.append(unit)
    table.columns.append(column)


def time_base(table: Table, raster_s: float | None, window: tuple[int | None, int | None],
              origin_ns: int) -> np.ndarray:
    """The table's times (int64 ns): the raster over the window, or the union of the sample times."""
    if raster_s is None:
        times = np.sort(np.concatenate([t for t, _ in table.sources.values()]))  # np.unique hashes: 30x slower
        return times[np.concatenate([[True], times[1:] != times[:-1]])] if times.size else times
    first = min(int(t[0]) for t, _ in table.sources.values())
    last = max(int(t[-1]) for t, _ in table.sources.values())
    start = window[0] if window[0] is not None else origin_ns
    end = window[1] if window[1] is not None else last
    step = int(round(raster_s * 1e9))
    if first > start:  # begin on the first tick with data
        start += (first - start) // step * step
    return start + step * np.arange((end - start) // step + 1, dtype=np.int64)


def held(time_ns: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The row in force at each ``at`` (latest sample at or before it), and which are valid."""
    index = np.searchsorted(time_ns, at, side="right") - 1
    valid = index >= 0
    index = np.maximum(index, 0)
    valid &= (at - time_ns[index]) <= int(HOLD_LIMIT_S * 1e9)
    return index, valid


def row_blocks(table: Table, times: np.ndarray) -> Iterator[tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]]:
    """(times, column values, column validity) a block of rows at a time; ECU integers in their own type."""
    for start in range(0, times.size, ROWS_PER_BLOCK):
        at = times[start:start + ROWS_PER_BLOCK]
        per_source = {topic: held(t, at) for topic, (t, _) in table.sources.items()}
        values = [table.texts[n][per_source[topic][0]] if n in table.texts
                  else table.exact[(topic, k)][per_source[topic][0]] if (topic, k) in table.exact
                  else table.sources[topic][1][per_source[topic][0], k] for n, (topic, k) in enumerate(table.columns)]
        # A CAN signal's NaN is no value (a multiplexed signal in another page's frame): empty, null, as no sample.
        valid = [per_source[topic][1] & ~np.isnan(v) if topic.startswith("/vehicle/") and v.dtype.kind == "f"
                 else per_source[topic][1] for v, (topic, _) in zip(values, table.columns)]
        yield at, values, valid
