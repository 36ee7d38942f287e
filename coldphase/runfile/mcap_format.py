"""The MCAP run file (docs/file-format.md): writer, reader and recovery side by side.

The writer closes an MCAP chunk at every flush: mcap's stream reader can only salvage
complete chunks after a kill -9 (field notes: the open chunk is lost), so a chunk per
flush bounds the loss to what arrived since the last flush.
"""

from __future__ import annotations

import io
import json
import os
import time
import zlib
from collections import defaultdict
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, BinaryIO

from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, McapRecord, Message, Metadata, Schema
from mcap.stream_reader import MAGIC_SIZE, StreamReader, breakup_chunk
from mcap.summary import Summary
from mcap.writer import CompressionType, Writer

from coldphase.errors import BadInputError, DiskFullError, os_reason
from coldphase.runfile import cdr
from coldphase.runfile.base import (A2L_NAME, DBC_NAME, LIBRARY, TEST_NAME, Recovered, RunData, RunWriter, check_file,
                         concat_xcp, parse_test_toml)
from coldphase.records import FrameBatch, SignalBatch, XcpDaqBatch

MAGIC = b"\x89MCAP0\r\n"
FOOTER_BYTES = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, crc
FRAMES_TOPIC = "/can/frames"
XCP_TOPIC = "/xcp/daq"
EVENTS_TOPIC = "/recorder/events"
QUALITY_TOPIC = "/can/quality"
SIGNALS_PREFIX = "/ecu/"
RUN_METADATA = "coldphase.run"
TEST_METADATA = "coldphase.test"
BATCH_ROWS = 10_000  # frames or samples per message (docs/file-format.md)
MEDIA_TYPES = {DBC_NAME: "application/x-dbc", A2L_NAME: "application/x-a2l", TEST_NAME: "application/toml"}
_BY_SUFFIX = {".dbc": "application/x-dbc", ".a2l": "application/x-a2l", ".toml": "application/toml",
              ".arxml": "application/xml", ".kcd": "application/xml", ".sym": "text/plain"}


def media_type(name: str) -> str:
    """An attachment's media type: the run's own files by name, a user's database (an export's --dbc) by suffix."""
    return MEDIA_TYPES.get(name) or _BY_SUFFIX.get(Path(name).suffix.lower(), "application/octet-stream")

EVENT_SCHEMA = json.dumps({
    "title": "coldphase.RecorderEvent", "type": "object",
    "properties": {"time_ns": {"type": "integer"}, "kind": {"type": "string"}, "detail": {"type": "string"}},
}).encode()
QUALITY_SCHEMA = json.dumps({
    "title": "coldphase.FrameQuality", "type": "object",
    "description": "running counters per CAN id: checksum failures, counter jumps, wrong DLC, unknown ids",
}).encode()

# A chunk claiming to inflate past this is damaged, not data: refuse it before
# zstd tries to allocate what a flipped bit asks for.
MAX_CHUNK_BYTES = 1 << 30


def _stamp(value: int) -> int:
    """MCAP times are unsigned; a batch stamped before 1970 is pinned at 0 in the header only."""
    return max(0, int(value))


class McapRunWriter(RunWriter):
    """Buffers up to BATCH_ROWS rows per message and closes a zstd chunk at every flush."""

    def __init__(self, path: Path, **kw: Any) -> None:
        super().__init__(path, **kw)
        try:
            self._file = open(self.path, "wb")
        except OSError as error:
            raise DiskFullError(f"cannot create {self.path}: {os_reason(error)}") from error
        self._mcap = Writer(self._file, compression=CompressionType.ZSTD)
        self._mcap.start(library=LIBRARY)
        frame_schema = self._mcap.register_schema(cdr.FRAME_SCHEMA_NAME, "ros2msg", cdr.FRAME_SCHEMA.encode())
        self._signal_schema = self._mcap.register_schema(
            cdr.SIGNAL_SCHEMA_NAME, "ros2msg", cdr.SIGNAL_SCHEMA.encode())
        self._typed_signal_schema = self._mcap.register_schema(
            cdr.TYPED_SIGNAL_SCHEMA_NAME, "ros2msg", cdr.TYPED_SIGNAL_SCHEMA.encode())
        xcp_schema = self._mcap.register_schema(cdr.XCP_SCHEMA_NAME, "ros2msg", cdr.XCP_SCHEMA.encode())
        event_schema = self._mcap.register_schema("coldphase.RecorderEvent", "jsonschema", EVENT_SCHEMA)
        quality_schema = self._mcap.register_schema("coldphase.FrameQuality", "jsonschema", QUALITY_SCHEMA)
        self._frames_channel = self._mcap.register_channel(FRAMES_TOPIC, "cdr", frame_schema)
        self._xcp_channel = self._mcap.register_channel(XCP_TOPIC, "cdr", xcp_schema)
        self._events_channel = self._mcap.register_channel(EVENTS_TOPIC, "json", event_schema)
        self._quality_channel = self._mcap.register_channel(QUALITY_TOPIC, "json", quality_schema)
        self._signal_channels: dict[str, int] = {}
        self._signal_names: dict[str, list[str]] = {}
        self._signal_types: dict[str, list[str] | None] = {}  # raster -> column types; None: all float64
        self._frames: list[FrameBatch] = []
        self._xcp: list[XcpDaqBatch] = []
        self._signals: dict[str, list[SignalBatch]] = defaultdict(list)
        self._closed = False
        # Metadata and attachments go first, outside chunks: a killed recorder keeps them.
        try:
            self._mcap.add_metadata(RUN_METADATA, self.recorder)
            if self.test_toml is not None:
                self._mcap.add_metadata(TEST_METADATA, {"toml": self.test_toml})
            now = time.time_ns()
            for name, text in ((DBC_NAME, self.dbc), (A2L_NAME, self.a2l), (TEST_NAME, self.test_toml)):
                if text is not None:
                    self._mcap.add_attachment(now, now, name, MEDIA_TYPES[name], text.encode())
        except OSError as error:
            self._file.close()
            raise DiskFullError(f"cannot write {self.path}: {os_reason(error)}") from error
        self.flush()

    def write_frames(self, batch: FrameBatch) -> None:
        if len(batch):
            self._frames.append(batch)
            if sum(len(b) for b in self._frames) >= BATCH_ROWS:
                self._emit_frames(final=False)
        self._maybe_flush()

    def write_signals(self, batch: SignalBatch) -> None:
        known = self._signal_names.setdefault(batch.raster, list(batch.names))
        if list(batch.names) != known:
            raise ValueError(f"raster {batch.raster} changed its variables from {known} to {batch.names}")
        if len(batch):
            pending = self._signals[batch.raster]
            pending.append(batch)
            if sum(len(b) for b in pending) >= BATCH_ROWS:
                self._emit_signals(batch.raster, final=False)
        self._maybe_flush()

    def write_xcp(self, batch: XcpDaqBatch) -> None:
        if len(batch):
            self._xcp.append(batch)
            if sum(len(b) for b in self._xcp) >= BATCH_ROWS:
                self._emit_xcp()
        self._maybe_flush()

    def write_event(self, time_ns: int, kind: str, detail: str) -> None:
        record = {"time_ns": int(time_ns), "kind": kind, "detail": detail}
        self._add(self._events_channel, time_ns, time_ns, json.dumps(record).encode())
        self._maybe_flush()

    def write_quality(self, quality: dict[str, Any]) -> None:
        now = time.time_ns()
        self._add(self._quality_channel, now, now, json.dumps(quality).encode())
        self._maybe_flush()

    def flush(self) -> None:
        """Everything handed over so far into one closed chunk on disk (fsync if asked)."""
        self._emit_frames(final=True)
        self._emit_xcp()
        for raster in list(self._signals):
            self._emit_signals(raster, final=True)
        try:
            self._mcap.flush()
            if self.fsync:
                os.fsync(self._file.fileno())
        except OSError as error:
            raise DiskFullError(f"cannot write {self.path}: {os_reason(error)}") from error
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
            self._mcap.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        except OSError as error:
            raise DiskFullError(f"cannot finish {self.path}: {os_reason(error)}") from error
        finally:
            self._file.close()

    def _maybe_flush(self) -> None:
        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def _add(self, channel: int, log_time: int, publish_time: int, data: bytes) -> None:
        try:
            self._mcap.add_message(channel, _stamp(log_time), data, _stamp(publish_time))
        except OSError as error:  # a chunk grew past chunk_size and was written out
            raise DiskFullError(f"cannot write {self.path}: {os_reason(error)}") from error

    def _emit_frames(self, final: bool) -> None:
        if not self._frames:
            return
        pending = FrameBatch.concat(self._frames)
        whole = len(pending) if final else len(pending) // BATCH_ROWS * BATCH_ROWS
        for start in range(0, whole, BATCH_ROWS):
            part = pending.take(slice(start, min(start + BATCH_ROWS, whole)))
            stamps = part.timestamp_ns
            self._add(self._frames_channel, stamps.max(), stamps.min(), cdr.encode_frames(part))
        self._frames = [pending.take(slice(whole, None))] if whole < len(pending) else []

    def _emit_xcp(self) -> None:
        """All pending DAQ packets as one message (they come in batches of DTOs already)."""
        if self._xcp:
            batch, self._xcp = concat_xcp(self._xcp), []
            self._add(self._xcp_channel, batch.timestamp_ns.max(), batch.timestamp_ns.min(), cdr.encode_xcp(batch))

    def _emit_signals(self, raster: str, final: bool) -> None:
        if not self._signals.get(raster):
            return
        pending = SignalBatch.concat(self._signals.pop(raster))
        if raster not in self._signal_channels:  # a raster with integer columns gets the typed schema
            types = cdr.column_types(pending) if pending.exact else None
            self._signal_types[raster] = types
            self._signal_channels[raster] = self._mcap.register_channel(
                SIGNALS_PREFIX + raster, "cdr", self._typed_signal_schema if types else self._signal_schema)
        types = self._signal_types[raster]
        whole = len(pending) if final else len(pending) // BATCH_ROWS * BATCH_ROWS
        for start in range(0, whole, BATCH_ROWS):
            part = pending.rows(slice(start, min(start + BATCH_ROWS, whole)))
            self._add(self._signal_channels[raster], part.timestamp_ns.max(), part.timestamp_ns.min(),
                      cdr.encode_typed_signals(part, types) if types else cdr.encode_signals(part))
        if whole < len(pending):
            self._signals[raster] = [pending.rows(slice(whole, None))]


class McapScan:
    """Every intact record of an MCAP file in file order, for the reader, ``recover`` and
    the MF4 converter alike. A closed file is read through its summary and chunk index;
    an unclosed or damaged one, one closed without a summary (the spec allows it), or one
    whose messages stand outside chunks (another tool's layout), record by record, skipping
    damaged chunks and stopping at the first broken record. Never raises for damage: it sets
    ``complete`` and ``notes``.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.complete = True
        self.notes: list[str] = []
        check_file(self.path)
        self.size = self.path.stat().st_size
        with open(self.path, "rb") as file:
            if file.read(MAGIC_SIZE) != MAGIC:
                raise BadInputError(f"{self.path} is not an MCAP file")

    def records(self) -> Iterator[McapRecord]:
        self.complete, self.notes = True, []
        with open(self.path, "rb") as file:
            summary = self._summary(file)
            if summary is not None and summary.chunk_indexes:
                yield from self._indexed(file, summary)
            else:  # no summary, or one that indexes no chunk: the messages may stand outside chunks (the
                yield from self._stream(file)  # spec allows it; the mcap Writer's use_chunking=False writes so)

    def _damaged(self, note: str) -> None:
        self.complete = False
        self.notes.append(note)

    def _summary(self, file: io.BufferedReader) -> Summary | None:
        """The summary, if the file was closed and its summary CRC matches. The mcap
        reader does not check that CRC, and a flipped bit in a chunk index would make
        it skip good chunks, so it is checked here (zlib over the bytes the footer covers).
        """
        file.seek(self.size - MAGIC_SIZE)
        if self.size < MAGIC_SIZE * 2 + FOOTER_BYTES or file.read(MAGIC_SIZE) != MAGIC:
            return None  # never closed: no footer, no summary
        file.seek(self.size - MAGIC_SIZE - FOOTER_BYTES)
        footer = file.read(FOOTER_BYTES)
        summary_start = int.from_bytes(footer[9:17], "little")
        summary_crc = int.from_bytes(footer[25:29], "little")
        if footer[0] == Opcode.FOOTER and summary_start == 0:
            return None  # closed without a summary section, as the spec allows: read record by record
        if footer[0] != Opcode.FOOTER or not 0 < summary_start < self.size - MAGIC_SIZE - FOOTER_BYTES:
            self.notes.append("the footer is damaged: read record by record")
            return None
        file.seek(summary_start)
        covered = file.read(self.size - MAGIC_SIZE - 4 - summary_start)
        if summary_crc and zlib.crc32(covered) != summary_crc:
            self.notes.append("the summary section fails its CRC: read record by record")
            return None
        try:
            file.seek(0)
            return SeekingReader(file, record_size_limit=self.size).get_summary()
        except Exception as error:  # noqa: BLE001 - any parse failure means "no usable index"
            self.notes.append(f"the summary section is unreadable ({_why(error)}): read record by record")
            return None

    def _indexed(self, file: io.BufferedReader, summary: Summary) -> Iterator[McapRecord]:
        yield from summary.schemas.values()
        yield from summary.channels.values()
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            try:
                file.seek(index.chunk_start_offset)
                chunk = next(StreamReader(file, skip_magic=True, emit_chunks=True,
                                          record_size_limit=self.size).records)
                if not isinstance(chunk, Chunk):
                    raise ValueError("the index points at no chunk")
            except Exception as error:  # noqa: BLE001 - damaged bytes may fail in any parser step
                self._damaged(f"chunk at byte {index.chunk_start_offset} is unreadable ({_why(error)}): skipped")
                continue
            yield from self._unchunk(chunk, index.chunk_start_offset)
        for kind, indexes in (("attachment", summary.attachment_indexes), ("metadata", summary.metadata_indexes)):
            for entry in indexes:
                try:
                    file.seek(entry.offset)
                    record = next(StreamReader(file, skip_magic=True, record_size_limit=self.size).records)
                    if not isinstance(record, (Attachment, Metadata)):
                        raise ValueError(f"the index points at a {type(record).__name__}")
                except Exception as error:  # noqa: BLE001
                    self._damaged(f"{kind} at byte {entry.offset} is unreadable ({_why(error)}): skipped")
                    continue
                yield record

    def _stream(self, file: io.BufferedReader) -> Iterator[McapRecord]:
        file.seek(0)
        reader = StreamReader(file, emit_chunks=True, record_size_limit=self.size)
        records = reader.records
        closed = False
        while True:
            offset = file.tell()
            try:
                record = next(records)
            except StopIteration:
                closed = True
                break
            except Exception as error:  # noqa: BLE001 - the generator is dead after any error
                if offset < self.size:
                    self._damaged(f"file was not closed or is cut/damaged at byte {offset} ({_why(error)}): "
                                  "recovered every complete chunk before it")
                break
            if isinstance(record, Chunk):
                yield from self._unchunk(record, offset)
            elif isinstance(record, (Schema, Channel, Message, Attachment, Metadata)):
                yield record
        if not closed:
            self.complete = False
            if not self.notes:
                self.notes.append("file was not closed: recovered up to the last flushed chunk")
        elif self.notes:
            self.complete = False  # closed, but its summary was damaged

    def _unchunk(self, chunk: Chunk, offset: int) -> list[McapRecord]:
        if chunk.uncompressed_size > MAX_CHUNK_BYTES:
            self._damaged(f"chunk at byte {offset} claims {chunk.uncompressed_size} bytes: skipped")
            return []
        try:
            return breakup_chunk(chunk, validate_crc=True)
        except Exception as error:  # noqa: BLE001 - zstd, CRC or record errors all mean "damaged"
            self._damaged(f"chunk at byte {offset} is damaged ({_why(error)}): skipped")
            return []


def _why(error: Exception) -> str:
    text = str(error).splitlines()[0] if str(error) else ""
    return f"{type(error).__name__}: {text}"[:160] if text else type(error).__name__


class Collector:
    """Decodes a scan's messages into a RunData. Column batches are kept for the result,
    or handed to ``on_frames`` / ``on_signals`` instead when the caller streams them on
    (the MF4 converter, ``recover``) so a long run never sits in memory whole.
    """

    def __init__(self, scan: McapScan, on_frames: Callable[[FrameBatch], None] | None = None,
                 on_signals: Callable[[SignalBatch], None] | None = None,
                 on_xcp: Callable[[XcpDaqBatch], None] | None = None) -> None:
        self.scan = scan
        self.channels: dict[int, Channel] = {}
        self.frames: list[FrameBatch] = []
        self.signals: dict[str, list[SignalBatch]] = defaultdict(list)
        self.on_frames = on_frames or self.frames.append
        self.on_signals = on_signals or (lambda batch: self.signals[batch.raster].append(batch))
        self.xcp: list[XcpDaqBatch] = []
        self.on_xcp = on_xcp or self.xcp.append
        self.frame_count = 0
        self.sample_count = 0
        self.events: list[dict[str, Any]] = []
        self.quality: dict[str, Any] = {}
        self.recorder: dict[str, str] = {}
        self.test_toml: str | None = None
        self.attachments: dict[str, bytes] = {}
        self.bad_messages = 0
        self.schemas: dict[int, Schema] = {}
        self.foreign: dict[str, int] = {}  # topic not in our layout -> messages on it

    def add(self, record: McapRecord) -> None:
        if isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Attachment):
            self.attachments[record.name] = record.data
        elif isinstance(record, Metadata):
            if record.name == RUN_METADATA:
                self.recorder = dict(record.metadata)
            elif record.name == TEST_METADATA:
                self.test_toml = record.metadata.get("toml")
        elif isinstance(record, Message):
            self._message(record)

    def _message(self, message: Message) -> None:
        channel = self.channels.get(message.channel_id)
        if channel is None:
            self.bad_messages += 1
            return
        topic = channel.topic
        try:
            if topic == FRAMES_TOPIC:
                frames = cdr.decode_frames(message.data)
                self.frame_count += len(frames)
                self.on_frames(frames)
            elif topic.startswith(SIGNALS_PREFIX):
                schema = self.schemas.get(channel.schema_id)
                typed = schema is not None and schema.name == cdr.TYPED_SIGNAL_SCHEMA_NAME
                signals = cdr.decode_signals(message.data, topic[len(SIGNALS_PREFIX):], typed)
                self.sample_count += signals.values.size
                self.on_signals(signals)
            elif topic == XCP_TOPIC:
                self.on_xcp(cdr.decode_xcp(message.data))
            elif topic == EVENTS_TOPIC:
                self.events.append(json.loads(message.data))
            elif topic == QUALITY_TOPIC:
                self.quality = json.loads(message.data)
            else:
                self.foreign[topic] = self.foreign.get(topic, 0) + 1
        except ValueError:  # CdrError, or JSON that is not JSON (json.JSONDecodeError is a ValueError)
            self.bad_messages += 1

    def foreign_topics(self) -> str:
        """The topics of another writer's layout (a ROS bag, a JSON or protobuf logger), with their schemas."""
        described = set()
        for channel in self.channels.values():
            if channel.topic in self.foreign:
                schema = self.schemas.get(channel.schema_id)
                described.add(f"{channel.topic} [{schema.name} ({schema.encoding})]" if schema is not None
                              else f"{channel.topic} [{channel.message_encoding}]")
        return ", ".join(sorted(described)[:6]) + (" ..." if len(described) > 6 else "")

    def only_foreign(self) -> bool:
        """Nothing of ours in the file, but messages of another layout."""
        return bool(self.foreign) and not (self.frame_count or self.sample_count or self.xcp or self.events
                                           or self.recorder)

    def run_data(self) -> RunData:
        notes = list(self.scan.notes)
        if self.foreign:
            notes.append(f"topics of another layout ignored: {self.foreign_topics()}")
        if self.bad_messages:
            notes.append(f"{self.bad_messages} messages could not be decoded: skipped")
        signals = {}
        for raster, batches in self.signals.items():
            if any(b.names != batches[0].names for b in batches):
                raise BadInputError(f"{self.scan.path}: raster {raster} changes its variables mid-run")
            signals[raster] = SignalBatch.concat(batches)
        metadata = {"recorder": self.recorder, "test_toml": self.test_toml,
                    "test": _test_or_note(self.test_toml, notes)}
        # Records outside chunks have no CRC the mcap reader checks; the test metadata
        # (the bag results) is stored twice, so a damaged copy shows as a mismatch.
        attached = self.attachments.get(TEST_NAME)
        copies_agree = attached is None or self.test_toml is None or attached == self.test_toml.encode()
        if not copies_agree:
            notes.append("the two embedded copies of the test metadata differ (file damaged)")
        return RunData(FrameBatch.concat(self.frames), signals, self.events, self.quality, metadata,
                       self.attachments, xcp=concat_xcp(self.xcp),
                       complete=self.scan.complete and not self.bad_messages and copies_agree, notes=notes)


def _test_or_note(text: str | None, notes: list[str]) -> dict[str, Any]:
    """The embedded test metadata parsed; a broken copy is noted, the sidecar may still fix it."""
    try:
        return parse_test_toml(text, "embedded test metadata")
    except BadInputError as error:
        notes.append(str(error))
        return {}


def read(path: Path) -> RunData:
    scan = McapScan(path)
    collector = Collector(scan)
    for record in scan.records():
        collector.add(record)
    if collector.only_foreign():
        raise BadInputError(f"{path}: an MCAP file of another layout (topics {collector.foreign_topics()}); "
                            f"coldphase reads {FRAMES_TOPIC} and {SIGNALS_PREFIX}RASTER (docs/file-format.md): "
                            "no CAN frames or ECU samples in it")
    return collector.run_data()


def recover(path: Path, out: Path | None) -> Recovered:
    """Copy every intact record of an unclosed or damaged MCAP into a new, closed one.

    Records are copied as they are (no re-encoding) into a temporary file renamed to
    the destination once complete. Without ``out`` the result takes the original's
    name and the original is kept as ``NAME.unclosed.mcap``: nothing is ever deleted.
    """
    scan = McapScan(path)
    if out is None:
        for _ in scan.records():
            pass
        if scan.complete:
            return Recovered(path, 0, 0, already_closed=True, notes=[])
        source = path.with_name(path.stem + ".unclosed.mcap")
        os.replace(path, source)
        scan, out = McapScan(source), path
    collector = Collector(scan, on_frames=_drop, on_signals=_drop, on_xcp=_drop)
    tmp = out.with_name(out.name + ".tmp")
    try:
        with open(tmp, "wb") as file:
            _copy(scan, collector, file)
        os.replace(tmp, out)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise DiskFullError(f"cannot write {out}: {os_reason(error)}") from error
    run = collector.run_data()
    return Recovered(out, collector.frame_count, collector.sample_count, already_closed=False, notes=run.notes)


def _drop(batch: object) -> None:
    """Recovery only counts the batches it copies."""


def _copy(scan: McapScan, collector: Collector, file: BinaryIO) -> None:
    writer = Writer(file, compression=CompressionType.ZSTD)
    writer.start(library=f"{LIBRARY} (recovered)")
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    for record in scan.records():
        collector.add(record)
        if isinstance(record, Schema) and record.id not in schema_ids:
            schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel) and record.id not in channel_ids:
            channel_ids[record.id] = writer.register_channel(
                record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0), dict(record.metadata))
        elif isinstance(record, Message) and record.channel_id in channel_ids:
            writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                               record.publish_time, record.sequence)
        elif isinstance(record, Attachment):
            writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, dict(record.metadata))
    writer.finish()
    file.flush()
    os.fsync(file.fileno())
