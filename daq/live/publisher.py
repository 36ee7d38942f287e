"""The Foxglove WebSocket server of a recording: a thread of its own that the writer only hands batches to.

The writer thread calls ``offer`` with each batch it has just written: one append to a bounded
deque, which never blocks and, when the viewer's thread falls behind (a starved machine),
forgets the oldest batch, counted in ``dropped``: the viewer loses samples, the file none.
Every 1/rate s the thread takes what is pending, keeps at most ``rate`` samples a second per
topic (``Thinner``), decodes only those, and logs them on the server's channels. The server
is the ``foxglove-sdk``'s (its Rust core speaks the Foxglove WebSocket protocol and sends to
each client from its own threads). Every topic (each DBC message, each XCP raster, the counters and
the events) is a channel before the server listens: a viewer that connects early is subscribed
before the first sample, and no subscription meets a channel being added. foxglove-sdk 0.30 sends
the advertisement of a channel added while a client is connected before it can take that
channel's subscription; the subscription then fails ("Unknown channel ID") and the viewer,
like the Foxglove app, never asks again.
"""

from __future__ import annotations

import json
import logging
import threading
from collections import deque
from collections.abc import Iterable
from typing import Any

from cantools.database.can import Database

from coldphase.errors import BadInputError, DeviceError, os_reason
from coldphase.records import FrameBatch, RecorderEvent, SignalBatch
from coldphase.runfile.mcap_format import EVENT_SCHEMA, EVENTS_TOPIC
from daq.export.foxglove import topic_schema
from daq.export.layout import build_layout
from daq.export.blocks import Block, Source
from daq.live.options import LiveOptions
from daq.live.status import STATUS_SCHEMA, STATUS_TOPIC
from daq.live.thin import Thinner
from daq.live.topics import LiveTopics, json_rows, message_source

PENDING = 2000  # batches waiting for the viewer's thread before the oldest is forgotten


class LivePublisher:
    def __init__(self, options: LiveOptions, db: Database | None, name: str, rasters: Iterable[Source] = ()) -> None:
        self.options = options
        self.name = name
        self.dropped = 0  # batches the viewer never saw (the file has them)
        self.published = 0  # messages logged to the server
        self.topics = LiveTopics(db, Thinner(options.rate_hz))
        self._sources = [message_source(m) for m in (db.messages if db else [])] + list(rasters)
        self._fields = {f"/{s.kind}/{s.source}": list(s.names) for s in self._sources}
        self._pending: deque[Any] = deque(maxlen=PENDING)
        self._status: dict[str, Any] | None = None
        self._channels: dict[str, Any] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="live", daemon=True)
        self._server: Any = None

    # ---- the writer's side -----------------------------------------------------------------
    def offer(self, record: Any) -> None:
        """Never blocks, never fails: the viewer's copy of a batch the file already has."""
        if len(self._pending) == PENDING:
            self.dropped += 1
        self._pending.append(record)

    def status(self, counters: dict[str, Any]) -> None:
        """The recorder's counters; the latest wins."""
        self._status = counters

    # ---- life cycle ----------------------------------------------------------------------------
    def __enter__(self) -> "LivePublisher":
        return self  # started already (start()): a port in use fails before anything is opened

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def url(self) -> str:
        host = self.options.host
        return f"ws://{f'[{host}]' if ':' in host else host}:{self.options.port}"

    def start(self) -> None:
        import foxglove

        _quiet(logging.getLogger("foxglove"))
        self._context = foxglove.Context()
        for topic, schema in ((STATUS_TOPIC, STATUS_SCHEMA), (EVENTS_TOPIC, EVENT_SCHEMA)):
            self._channel(topic, schema)
        for source in self._sources:
            topic = f"/{source.kind}/{source.source}"
            self._channel(topic, topic_schema(topic, source))
        try:
            self._server = foxglove.start_server(name=self.name, host=self.options.host, port=self.options.port,
                                                 context=self._context)
        except Exception as error:  # noqa: BLE001 - the SDK raises its own kinds; all mean "cannot listen"
            raise DeviceError(f"--live {self.options.host}:{self.options.port}: cannot listen: {error}") from None
        try:
            self._write_layout()
        except OSError as error:
            self._server.stop()
            raise BadInputError(f"cannot write the layout {self.options.layout}: {os_reason(error)}") from None
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(10)
        if self._server is not None:
            self._server.stop()
            self._server = None

    # ---- the viewer's thread -----------------------------------------------------------------
    def _run(self) -> None:
        period = 1.0 / self.options.rate_hz
        while not self._stop.wait(period):
            self._drain()

    def _drain(self) -> None:
        """What came since the last look; the frame batches as one (a few per millisecond arrive at
        full load, and each pass costs the same numpy calls whatever its size)."""
        pending, frames = self._pending, []
        while pending:
            record = pending.popleft()
            if isinstance(record, FrameBatch):
                frames.append(record)
            elif isinstance(record, SignalBatch):
                self._log_blocks(self.topics.signals(record, self._wanted))
            elif isinstance(record, RecorderEvent):
                self._log_event(record)
        if frames:
            self._log_blocks(self.topics.frames(FrameBatch.concat(frames), self._wanted))
        status, self._status = self._status, None
        if status is not None:
            self._channel(STATUS_TOPIC, STATUS_SCHEMA).log(json.dumps(status).encode(), log_time=status["time_ns"])
            self.published += 1

    def _wanted(self, source: Source) -> bool:
        """Whether a viewer watches ``source``; a topic the start did not know (a raster outside
        the plan) is added now, with the race above."""
        topic = f"/{source.kind}/{source.source}"
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channel(topic, topic_schema(topic, source))
            self._fields[topic] = list(source.names)
            self._rewrite_layout()
        return channel.has_sinks()

    def _channel(self, topic: str, schema: dict | bytes) -> Any:
        if topic not in self._channels:
            import foxglove

            self._channels[topic] = foxglove.Channel(topic, schema=_schema(schema), message_encoding="json",
                                                     context=self._context)
        return self._channels[topic]

    def _log_blocks(self, blocks: list[Block]) -> None:
        for block in blocks:
            channel = self._channels[block.topic]
            rows = json_rows(block.names, block.values, omit_absent=block.kind == "vehicle")
            for stamp, data in zip(block.time_ns.tolist(), rows):
                channel.log(data, log_time=max(stamp, 0))
            self.published += len(block)

    def _log_event(self, event: RecorderEvent) -> None:
        """Bus lost and back, XCP connection lost and its gap, samples lost: as the run file holds them."""
        channel = self._channel(EVENTS_TOPIC, EVENT_SCHEMA)
        message = {"time_ns": event.time_ns, "kind": event.kind, "detail": event.detail}
        channel.log(json.dumps(message).encode(), log_time=max(event.time_ns, 0))
        self.published += 1

    def _write_layout(self) -> None:
        self.options.layout.write_text(json.dumps(build_layout(self._fields), indent=1))

    def _rewrite_layout(self) -> None:
        try:
            self._write_layout()
        except OSError:  # it was written at the start; a later topic's panels are only missing from it
            return


def _schema(schema: dict | bytes) -> dict:
    return json.loads(schema) if isinstance(schema, bytes) else schema


def _quiet(logger: logging.Logger) -> None:
    """The SDK logs a client's failed handshake and the like through Python's logging; the live view
    on the terminal (rich) must not be torn by stray lines, and nothing here needs the operator."""
    logger.addHandler(logging.NullHandler())
    logger.propagate = False
