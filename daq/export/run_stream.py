"""A run file read as a stream of decoded blocks: one CAN message's or one XCP raster's samples at a time.

Exports must not hold a long run twice (raw frames and every decoded signal beside them), so
an MCAP run is read chunk by chunk with the run-file reader's own scan and collector
(``coldphase.runfile.mcap_format``): a first pass finds what a block needs before any block
is written (the DBC and test metadata, which a closed file indexes at its end, the earliest
time and which variables each raster holds), the second decodes one recorded batch (at most
10,000 frames) at a time. An MF4 run is read whole by asammdf (it has no partial read) and
then handed on in the same blocks.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from coldphase import dbcs
from coldphase.dbc_option import DbcOption
from coldphase.errors import DataError
from coldphase.records import FrameBatch, SignalBatch
from coldphase.runfile import read_run, sheet_of_run
from coldphase.runfile.base import DBC_NAME, TEST_NAME
from coldphase.runfile.meta import time_scale
from daq.export.blocks import Block, RunInfo, Source
from daq.export.can_decode import decode_frames
from daq.export.coverage import Coverage, Key, count_frames, coverage

SLICE_ROWS = 10_000  # rows per block when a whole run (MF4) is handed on


def _can_sources(databases: dbcs.Databases, cover: Coverage) -> dict[str, Source]:
    """A source per message that has frames to decode in the run, in the databases' order."""
    out = {}
    for message in databases.messages:
        count = cover.decoded.get(message.name, 0)
        if count:
            out[f"/vehicle/{message.name}"] = Source(
                "vehicle", message.name, [s.name for s in message.signals], [s.unit or "" for s in message.signals],
                [s.comment or "" for s in message.signals], count)
    return out


class _FirstPass:
    """Counts frames per channel, id and length, and samples per raster, and finds the earliest time."""

    def __init__(self) -> None:
        self.origin: int | None = None
        self.frame_counts: dict[Key, int] = {}
        self.special: dict[str, int] = {}  # error and remote frames
        self.rasters: dict[str, Source] = {}

    def _earliest(self, stamps: np.ndarray) -> None:
        if stamps.size:
            first = int(stamps.min())
            self.origin = first if self.origin is None else min(self.origin, first)

    def frames(self, batch: FrameBatch) -> None:
        self._earliest(batch.timestamp_ns)
        count_frames(batch, self.frame_counts, self.special)

    def signals(self, batch: SignalBatch) -> None:
        self._earliest(batch.timestamp_ns)
        units = list(batch.units) + [""] * (len(batch.names) - len(batch.units))
        source = self.rasters.setdefault(f"/ecu/{batch.raster}", Source("ecu", batch.raster, list(batch.names), units))
        source.samples += len(batch)


class RunStream:
    """``RunStream(path).info`` after the first pass; ``blocks()`` decodes the run one batch at a time."""

    def __init__(self, path: Path, *, dbc: Sequence[DbcOption] = ()) -> None:
        self.path = Path(path)
        self.dbc = tuple(dbc)  # the user's --dbc, checked by the caller (empty: the run's own DBC)
        self._mcap = self.path.suffix.lower() == ".mcap"
        self.info = self._first_pass()

    def _first_pass(self) -> RunInfo:
        first = _FirstPass()
        if self._mcap:
            from coldphase.runfile import mcap_format
            scan = mcap_format.McapScan(self.path)
            collector = mcap_format.Collector(scan, on_frames=first.frames, on_signals=first.signals,
                                              on_xcp=lambda batch: None)
            for record in scan.records():
                collector.add(record)
            run = collector.run_data()
        else:
            run = read_run(self.path)
            self._whole = run
            first.frames(run.frames)
            for batch in run.signals.values():
                first.signals(batch)
        if first.origin is None:
            raise DataError(f"{self.path}: the run holds no CAN frames and no ECU samples")
        return self._info(run.attachments, run.metadata.get("recorder") or {}, run.events, run.notes, first)

    def _info(self, attachments: dict[str, bytes], recorder: dict[str, Any], events: list[dict[str, Any]],
              notes: list[str], first: _FirstPass) -> RunInfo:
        notes = list(notes)
        attachments = dict(attachments)
        sidecar = sheet_of_run(self.path)
        if sidecar is not None:  # the lab's bag results are added there after the run (read_run's rule)
            attachments[TEST_NAME] = sidecar.read_bytes()
        databases = dbcs.for_run(attachments, notes, sum(first.frame_counts.values()), options=self.dbc)
        attachments = _with_databases_used(attachments, self.dbc, databases)
        cover = coverage(databases, first.frame_counts, first.special)
        notes.extend(cover.notes)
        sources = {**_can_sources(databases, cover), **first.rasters}
        assert first.origin is not None
        return RunInfo(self.path, first.origin, time_scale(recorder, self.path), databases, sources, attachments,
                       recorder, list(events), notes, cover)

    def blocks(self, wanted: set[str] | None = None) -> Iterator[Block]:
        """Every source's samples in file order; only the ``wanted`` signals when given."""
        if self._mcap:
            yield from self._mcap_blocks(wanted)
            return
        run = self._whole
        for start in range(0, len(run.frames), SLICE_ROWS):
            yield from decode_frames(run.frames.take(slice(start, start + SLICE_ROWS)), self.info, wanted)
        for batch in run.signals.values():
            for start in range(0, len(batch), SLICE_ROWS):
                yield from _ecu_block(batch.rows(slice(start, start + SLICE_ROWS)), self.info, wanted)

    def _mcap_blocks(self, wanted: set[str] | None) -> Iterator[Block]:
        from coldphase.runfile import mcap_format
        pending: list[Block] = []
        scan = mcap_format.McapScan(self.path)
        collector = mcap_format.Collector(
            scan, on_frames=lambda batch: pending.extend(decode_frames(batch, self.info, wanted)),
            on_signals=lambda batch: pending.extend(_ecu_block(batch, self.info, wanted)),
            on_xcp=lambda batch: None)
        for record in scan.records():
            collector.add(record)
            if pending:
                yield from pending
                pending.clear()


def _with_databases_used(attachments: dict[str, bytes], options: Sequence[DbcOption],
                         databases: dbcs.Databases) -> dict[str, bytes]:
    """The run's attachments with the user's --dbc files, which decoded the export, in place of the run's own
    DBC (kept where it decodes some messages: every --dbc for one channel). ``ch2-body.dbc`` for ``2:body.dbc``."""
    if not options:
        return attachments
    out = dict(attachments)
    if not any(bound.contract for bound in databases.bound):  # the run's own DBC's messages are the contract's
        out.pop(DBC_NAME, None)
    for option in options:
        name = option.path.name if option.channel is None else f"ch{option.channel}-{option.path.name}"
        out[name] = option.path.read_bytes()
    return out


def _ecu_block(batch: SignalBatch, info: RunInfo, wanted: set[str] | None) -> list[Block]:
    source = info.sources.get(f"/ecu/{batch.raster}")
    if source is None or not len(batch):
        return []
    columns = [k for k, name in enumerate(batch.names) if wanted is None or name in wanted]
    if not columns:
        return []
    values = np.asarray(batch.values, dtype=np.float64)[:, columns]
    names = [batch.names[k] for k in columns]
    return [Block("ecu", batch.raster, names, [source.units[k] for k in columns],
                  info.stretch(batch.timestamp_ns), values, {n: batch.exact[n] for n in names if n in batch.exact},
                  {n: batch.texts[n] for n in names if n in batch.texts})]
