"""Records as the viewer's topics, named and described as ``daq export --to foxglove`` names them.

A CAN message is ``/vehicle/NAME`` with its DBC signals, an XCP raster ``/ecu/RASTER`` with its
variables, each with the export's JSON schema (``daq.export.foxglove.topic_schema``) and values
rounded to the signal's resolution as the export writes them. Frames are thinned per message
before anything is decoded, and only for topics a viewer subscribed to, so an unwatched or fast
bus costs a few numpy calls. The one or two frames a message shows per look are decoded by
cantools frame by frame: the export's column decoder (``coldphase.codec``) pays a fixed cost per
signal and call that is ten times a single frame's decode.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import numpy as np
from cantools.database.can import Database, Message
from cantools.database.errors import DecodeError

from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_REMOTE, FrameBatch, SignalBatch
from daq.export.can_decode import resolution_decimals
from daq.export.blocks import Block, Source
from daq.live.thin import Thinner
from daq.sources.xcp.plan import PlannedList

Wanted = Callable[[Source], bool]  # creates the topic on first sight; True when a viewer subscribed to it


def message_source(message: Message) -> Source:
    return Source("vehicle", message.name, [s.name for s in message.signals], [s.unit or "" for s in message.signals],
                  [s.comment or "" for s in message.signals])


def raster_source(batch: SignalBatch) -> Source:
    return Source("ecu", batch.raster, list(batch.names), list(batch.units) or [""] * len(batch.names))


def planned_sources(plan: list[PlannedList]) -> list[Source]:
    """The XCP rasters as their batches will name them, known once the A2L is read."""
    return [Source("ecu", p.event.name, [m.name for m in p.measurements], [m.unit or "" for m in p.measurements])
            for p in plan]


class LiveTopics:
    def __init__(self, db: Database | None, thinner: Thinner) -> None:
        self.thinner = thinner
        self._messages = {int(m.frame_id) * 2 + int(bool(m.is_extended_frame)): m for m in db.messages} if db else {}
        self._sources = {key: message_source(m) for key, m in self._messages.items()}
        self._decimals = {key: [resolution_decimals(s) for s in m.signals] for key, m in self._messages.items()}

    def frames(self, batch: FrameBatch, wanted: Wanted) -> list[Block]:
        """The shown frames of ``batch`` decoded, a block per DBC message a viewer watches."""
        if not self._messages or not len(batch):
            return []
        data = (batch.flags & (FLAG_ERROR | FLAG_REMOTE)) == 0
        keys = batch.arbitration_id.astype(np.int64) * 2 + (batch.flags & FLAG_EXTENDED)
        lengths = batch.lengths()
        blocks = []
        for key in np.unique(keys[data]).tolist():
            source = self._sources.get(key)
            if source is None or not wanted(source):
                continue
            rows = np.flatnonzero((keys == key) & data)
            rows = rows[self.thinner.pick(key, batch.timestamp_ns[rows])]
            if rows.size:
                payloads = [batch.data[r, :n].tobytes() for r, n in zip(rows.tolist(), lengths[rows].tolist())]
                blocks.append(Block("vehicle", source.source, source.names, source.units, batch.timestamp_ns[rows],
                                    self._decode(key, payloads)))
        return blocks

    def _decode(self, key: int, payloads: list[bytes]) -> np.ndarray:
        """Physical values, a row per payload, rounded to each signal's resolution; NaN where a frame
        is too short for a signal or does not decode (it is shown as received, as the export shows it)."""
        message, decimals = self._messages[key], self._decimals[key]
        rows = []
        for payload in payloads:
            try:
                decoded = message.decode(payload, decode_choices=False, allow_truncated=True)
            except DecodeError:
                decoded = {}
            values = decoded if isinstance(decoded, dict) else {}  # a message without containers: always a dict
            rows.append([math.nan if not isinstance(v := values.get(s.name), (int, float))
                         else (float(v) if d is None else round(v, d)) for s, d in zip(message.signals, decimals)])
        return np.array(rows, np.float64)

    def signals(self, batch: SignalBatch, wanted: Wanted) -> list[Block]:
        """The shown samples of one XCP raster, when a viewer watches it."""
        source = raster_source(batch)
        if not len(batch) or not wanted(source):
            return []
        rows = self.thinner.pick(("ecu", batch.raster), batch.timestamp_ns)
        if not rows.size:
            return []
        return [Block("ecu", batch.raster, source.names, source.units, batch.timestamp_ns[rows], batch.values[rows])]


def json_rows(names: list[str], values: np.ndarray, *, omit_absent: bool = False) -> list[bytes]:
    """Rows as JSON objects, non-finite values null (left out with ``omit_absent``: a CAN message's signal
    with no value in the frame, a multiplexed one of another page), as the export writes them. The
    export formats a whole column in pyarrow, cheaper from some tens of rows on; a live topic gets one or
    two rows a look, for which pyarrow's fixed cost per call (a dozen calls per block) is the larger."""
    return [json.dumps({name: value if math.isfinite(value) else None for name, value in zip(names, row)
                        if not omit_absent or math.isfinite(value)}, separators=(",", ":")).encode()
            for row in values.tolist()]
