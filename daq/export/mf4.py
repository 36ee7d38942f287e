"""``--to mf4``: decoded physical channels in an MDF 4.10 file (asammdf), what CANape and INCA/MDA open.

As recorded, each CAN message and each XCP raster is a channel group with its own master
(seconds from the header's start time), the way a logger stores them, filled batch by batch
with asammdf's ``extend``; with ``--raster`` all channels share one group on the raster.
Channels carry their unit and, for CAN signals, the DBC comment; a value-to-text channel of an MF4
source also gives a string channel NAME_text with its texts. The run's DBC and test metadata are attached.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from asammdf import MDF, Signal

from coldphase.runfile.base import LIBRARY
from coldphase.runfile.mcap_format import media_type
from daq.export.blocks import Block, RunInfo, text_name
from daq.export.timebase import Table, row_blocks

EXTEND_ROWS = 50_000  # rows gathered per asammdf extend: each call has a fixed cost (coldphase/runfile/mf4_format.py)


class Mf4Export:
    def __init__(self, info: RunInfo) -> None:
        self.info = info
        self.mdf = MDF(version="4.10")
        self.mdf.header.start_time = _dt.datetime.fromtimestamp(info.origin_ns // 1000 / 1e6, _dt.timezone.utc)
        self.mdf.header.abs_time = info.origin_ns
        self.groups: dict[str, int] = {}
        self.pending: dict[str, list[Block]] = {}

    def _seconds(self, stamps: np.ndarray) -> np.ndarray:
        return (stamps - self.info.origin_ns).astype(np.float64) / 1e9

    def _comment(self, topic: str, name: str) -> str:
        source = self.info.sources[topic]
        comments = dict(zip(source.names, source.comments or []))
        return comments.get(name) or ""

    def add(self, block: Block) -> None:
        """A block of one source: its group is created on the first, extended every EXTEND_ROWS rows after."""
        pending = self.pending.setdefault(block.topic, [])
        pending.append(block)
        if block.topic not in self.groups or sum(len(b.time_ns) for b in pending) >= EXTEND_ROWS:
            self._flush(block.topic)

    def _flush(self, topic: str) -> None:
        blocks = self.pending.pop(topic, [])
        if not blocks:
            return
        times = self._seconds(np.concatenate([b.time_ns for b in blocks]))
        first = blocks[0]
        columns = [_column(blocks, k, name) for k, name in enumerate(first.names)]
        texts = {name: _encoded(np.concatenate([b.texts[name] for b in blocks])) for name in first.texts}
        if topic in self.groups:
            self.mdf.extend(self.groups[topic], [(times, None)] + [(c, None) for c in [*columns, *texts.values()]])
            return
        what = f"CAN message {first.source}" if first.kind == "vehicle" else f"ECU raster {first.source}"
        signals = [Signal(c, times, name=name, unit=unit, comment=self._comment(topic, name))
                   for c, name, unit in zip(columns, first.names, first.units)]
        signals += [Signal(c, times, name=text_name(name), comment=f"{name}'s text", encoding="utf-8")
                    for name, c in texts.items()]
        self.mdf.append(signals, acq_name=first.source, comment=f"{what}, decoded physical values",
                        common_timebase=True)
        self.groups[topic] = len(self.mdf.groups) - 1

    def add_table(self, table: Table, times: np.ndarray) -> None:
        """All columns on one raster: one group, extended a row block at a time."""
        for at, values, valid in row_blocks(table, times):
            seconds = self._seconds(at)
            columns = [_encoded(np.where(ok, v, "")) if n in table.texts else np.where(ok, v, np.nan)
                       for n, (v, ok) in enumerate(zip(values, valid))]
            if "raster" in self.groups:
                self.mdf.extend(self.groups["raster"], [(seconds, None)] + [(c, None) for c in columns])
                continue
            self.mdf.append([Signal(c, seconds, name=name, unit=unit, encoding="utf-8") for c, name, unit in
                             zip(columns, table.names, table.units)],
                            acq_name="raster", comment="decoded signals on one raster (latest sample held)",
                            common_timebase=True)
            self.groups["raster"] = len(self.mdf.groups) - 1

    def save(self, path: Path) -> None:
        for topic in list(self.pending):
            self._flush(topic)
        for name, data in self.info.attachments.items():
            self.mdf.attach(data, file_name=name, mime=media_type(name),
                            comment=name, compression=True)
        self.mdf.header.comment = f"<HDcomment><TX>decoded from {self.info.path.name} by {LIBRARY}</TX></HDcomment>"
        try:
            self.mdf.save(str(path), overwrite=True, compression=2)
        finally:
            self.mdf.close()


def _encoded(texts: np.ndarray) -> np.ndarray:
    """Texts as the UTF-8 byte strings asammdf stores (a string channel)."""
    return np.char.encode(texts.astype(str), "utf-8")


def _column(blocks: list[Block], k: int, name: str) -> np.ndarray:
    """Column ``k`` of the blocks: an ECU integer in its own type (float64 rounds 64-bit ones), else float64."""
    if all(name in b.exact for b in blocks):
        return np.concatenate([b.exact[name] for b in blocks])
    return np.ascontiguousarray(np.concatenate([b.values[:, k] for b in blocks]))


def write_mf4(blocks: Iterator[Block], info: RunInfo, path: Path, progress) -> int:
    """As recorded: every block into its source's group; returns the samples written."""
    export = Mf4Export(info)
    samples = 0
    for block in blocks:
        export.add(block)
        samples += len(block.time_ns)
        progress(len(block.time_ns))
    export.save(path)
    return samples
