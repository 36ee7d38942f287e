"""``--to foxglove``: an MCAP file Foxglove plots, one message per sample.

The run file itself batches up to 10,000 frames or samples into one message (right for
speed and crash safety), but Foxglove's Plot panel draws one point per message against its
log time, so nothing in it is plottable there. Here every frame of a CAN message becomes one
JSON message on ``/vehicle/NAME`` and every sample of an XCP raster one on ``/ecu/RASTER``,
log time = the sample's time, with a JSON schema per topic that gives each signal a
``number`` field and its unit in the field's description (a value-to-text channel of an MF4, gear
"P"/"R"/"N"/"D", also a ``string`` field NAME_text beside its code). The test metadata, DBC and A2L
travel as attachments, the recorder's info and this export's as metadata.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from coldphase.runfile.base import LIBRARY, TEST_NAME
from coldphase.runfile.mcap_format import EVENT_SCHEMA, EVENTS_TOPIC, RUN_METADATA, TEST_METADATA, media_type
from daq.export.arrow_columns import binary_column, constant, from_numpy
from daq.export.mcap_bulk import BulkMcapWriter
from daq.export.blocks import Block, RunInfo, Source, text_name

EXPORT_METADATA = "coldphase.export"


def topic_schema(topic: str, source: Source, texts: Sequence[str] = ()) -> dict:
    """A JSON schema with one number per signal, its unit (and DBC comment) in the description, and a string
    beside each text channel's number (``texts``)."""
    what = (f"CAN message {source.source} decoded with the run's DBC, one message per frame"
            if source.kind == "vehicle" else f"ECU variables of the {source.source} XCP raster, one message per sample")
    comments = source.comments or [""] * len(source.names)
    properties = {
        name: {"type": "number", "description": f"unit: {unit or '-'}" + (f"; {comment}" if comment else "")}
        for name, unit, comment in zip(source.names, source.units, comments)}
    for name in texts:
        properties[text_name(name)] = {"type": "string", "description": f"{name}'s text (the file's value-to-text "
                                                                        "table) for the number in its own field"}
    return {"title": f"coldphase{topic.replace('/', '.')}", "description": what, "type": "object",
            "properties": properties}


def json_parts(names: list[str], values: np.ndarray, texts: dict[str, np.ndarray] | None = None) -> list:
    """Rows of ``values`` as JSON objects, in pieces whose row-wise concatenation is each row's text: constant
    keys and punctuation, and each column formatted in pyarrow (C++; per-row Python formatting costs more than
    writing the MCAP). Non-finite values (JSON has none) are null. A text channel's texts follow as strings."""
    parts: list[object] = []
    for k, name in enumerate(names):
        column = np.ascontiguousarray(values[:, k])
        text = pc.cast(from_numpy(column), pa.string())
        finite = np.isfinite(column)
        if not finite.all():
            text = pc.if_else(from_numpy(finite), text, constant(b"null", pa.string()))
        parts += [("{" if k == 0 else ",") + json.dumps(name) + ":", text]
    for name, column in (texts or {}).items():
        parts += ["," + json.dumps(text_name(name)) + ":", _json_strings(column)]
    parts.append("}")
    return parts


def json_rows_omitting(names: list[str], values: np.ndarray, texts: dict[str, np.ndarray] | None = None) -> list:
    """As ``json_parts``, but a non-finite value's field is left out of its row: a CAN message's
    multiplexed signal where its multiplexer selects another page has no value, not a null one."""
    pieces: list[object] = [constant(b"{", pa.string())]
    for k, name in enumerate(names):
        column = np.ascontiguousarray(values[:, k])
        field = pc.binary_join_element_wise(json.dumps(name) + ":", pc.cast(from_numpy(column), pa.string()), ",", "")
        pieces.append(pc.if_else(from_numpy(np.isfinite(column)), field, constant(b"", pa.string())))
    for name, column in (texts or {}).items():
        pieces.append(pc.binary_join_element_wise(json.dumps(text_name(name)) + ":", _json_strings(column), ",", ""))
    row = pc.utf8_rtrim(pc.binary_join_element_wise(*pieces, ""), characters=",")
    return [row, "}"]


def _json_strings(column: np.ndarray) -> pa.Array:
    """Each sample's text as a JSON string: quoted once per distinct text (a table has a few), then taken."""
    distinct, index = np.unique(column.astype(str), return_inverse=True)
    quoted = binary_column([json.dumps(str(text)).encode() for text in distinct], pa.string())
    return quoted.take(from_numpy(index.astype(np.int64).ravel()))


def json_messages(names: list[str], values: np.ndarray) -> list[bytes]:
    """Rows of ``values`` as JSON objects, one ``bytes`` a row (``json_parts`` joined)."""
    return pc.binary_join_element_wise(*json_parts(names, values), "").cast(pa.binary()).to_pylist()


class FoxgloveWriter:
    """Writes blocks as they come, a block's messages at once; a topic's channel is registered on its first block."""

    def __init__(self, file, info: RunInfo) -> None:
        self.info = info
        self.mcap = BulkMcapWriter(file, library=LIBRARY)
        self.channels: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self.fields: dict[str, list[str]] = {}  # topic -> the fields written
        self._metadata_and_attachments()

    def _metadata_and_attachments(self) -> None:
        info = self.info
        self.mcap.add_metadata(RUN_METADATA, {str(k): str(v) for k, v in info.recorder.items()})
        if TEST_NAME in info.attachments:
            self.mcap.add_metadata(TEST_METADATA, {"toml": info.attachments[TEST_NAME].decode(errors="replace")})
        self.mcap.add_metadata(EXPORT_METADATA, {
            "source": info.path.name, "writer": LIBRARY, "origin_ns": str(info.origin_ns),
            "time_scale": f"{info.time_scale:g}",
            "log_time": "the sample's time on the vehicle's clock (Unix epoch ns); a source run N x real time "
                        "is stretched back as t0 + (t - t0) * N"})
        for name, data in info.attachments.items():
            self.mcap.add_attachment(info.origin_ns, info.origin_ns, name,
                                     media_type(name), data)

    def _channel(self, block: Block) -> int:
        topic = block.topic
        if topic not in self.channels:
            source = self.info.sources[topic]
            shown = Source(source.kind, source.source, block.names, block.units,
                           [c for n, c in zip(source.names, source.comments or [""] * len(source.names))
                            if n in block.names])
            schema = self.mcap.add_schema(f"coldphase{topic.replace('/', '.')}", "jsonschema",
                                          json.dumps(topic_schema(topic, shown, list(block.texts))).encode())
            self.channels[topic] = self.mcap.add_channel(topic, "json", schema)
            self.counts[topic] = 0
            self.fields[topic] = list(block.names) + [text_name(name) for name in block.texts]
        return self.channels[topic]

    def write(self, block: Block) -> None:
        channel = self._channel(block)
        stamps = np.maximum(block.time_ns, 0)  # MCAP times are unsigned
        absent = block.kind == "vehicle" and not np.isfinite(block.values).all()  # a multiplexed signal's pages
        parts = (json_rows_omitting if absent else json_parts)(block.names, block.values, block.texts)
        self.mcap.add_messages(channel, stamps, parts)
        self.counts[block.topic] += len(stamps)

    def events(self, start_ns: int | None, end_ns: int | None) -> None:
        """The recorder's events (bus lost, XCP gaps) as they were, on vehicle time."""
        if not self.info.events:
            return
        schema = self.mcap.add_schema("coldphase.RecorderEvent", "jsonschema", EVENT_SCHEMA)
        channel = self.mcap.add_channel(EVENTS_TOPIC, "json", schema)
        stamps = self.info.stretch(np.array([int(e.get("time_ns", 0)) for e in self.info.events], np.int64))
        kept = [(max(int(stamp), 0), json.dumps(event)) for stamp, event in zip(stamps, self.info.events)
                if (start_ns is None or stamp >= start_ns) and (end_ns is None or stamp <= end_ns)]
        if kept:
            self.mcap.add_messages(channel, np.array([stamp for stamp, _ in kept], np.int64),
                                   [binary_column([text.encode() for _, text in kept], pa.string())])

    def finish(self) -> None:
        self.mcap.finish()


def write_foxglove(blocks: Iterator[Block], info: RunInfo, path: Path, window: tuple[int | None, int | None],
                   progress: Callable[[int], None]) -> tuple[dict[str, int], dict[str, list[str]]]:
    """All blocks into ``path``; returns the messages written per topic, and each topic's fields."""
    with open(path, "wb") as file:
        writer = FoxgloveWriter(file, info)
        for block in blocks:
            writer.write(block)
            progress(len(block))
        writer.events(*window)
        writer.finish()
    return writer.counts, writer.fields
