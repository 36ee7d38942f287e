"""The MDF 4 run file (docs/file-format.md): writer, reader and recovery side by side.

asammdf can only write an MDF file whole, at ``save()``: it has no append that survives
a kill. So while recording, the .mf4 writer keeps a crash-safe MCAP journal beside it
(``NAME.mf4.journal.mcap``, a chunk per flush) and converts it to MDF 4 at close;
``daq recover`` runs the same conversion on a journal left by a killed recorder.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import gc
import io
import json
import logging
import os
import sys
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Final, cast

import numpy as np
from asammdf import MDF, Signal
from asammdf.blocks.mdf_common import GroupV4
from asammdf.blocks.v4_blocks import SourceInformation
from asammdf.blocks.v4_constants import BUS_TYPE_CAN, FLAG_CG_BUS_EVENT, SOURCE_BUS
from mcap.records import Channel, Message

from coldphase.errors import BadInputError, DiskFullError, os_reason
from coldphase.runfile import cdr, mcap_format, mdf_columns, mdf_physical
from coldphase.testsheet import JOURNAL_SUFFIX
from coldphase.runfile.base import (A2L_NAME, DBC_NAME, LIBRARY, TEST_NAME, Recovered, RunData, RunWriter, check_file,
                         concat_xcp, journal_path, parse_test_toml)
from coldphase.records import (FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FLAG_RX,
                         DLC_TO_LENGTH, FrameBatch, SignalBatch, XcpDaqBatch, payload_lengths)

EVENTS_NAME = "events.json"
QUALITY_NAME = "quality.json"
MIME = {DBC_NAME: "application/x-dbc", A2L_NAME: "application/x-a2l", TEST_NAME: "application/toml",
        EVENTS_NAME: "application/json", QUALITY_NAME: "application/json"}
EXTEND_ROWS = 50_000  # rows gathered per asammdf extend (~4 MB of CAN records)
COMPRESSION: Final = 2  # transposed deflate: ~10 bytes per 8-byte frame (field notes)

# The ASAM bus-logging channel layout, as python-can's MF4Writer and asammdf use it.
_DATA_FIELDS = [("BusChannel", "u1"), ("ID", "<u4"), ("IDE", "u1"), ("DLC", "u1"), ("DataLength", "u1"),
                ("DataBytes", "(64,)u1"), ("Dir", "u1"), ("EDL", "u1"), ("BRS", "u1"), ("ESI", "u1")]
_REMOTE_FIELDS = [("BusChannel", "u1"), ("ID", "<u4"), ("IDE", "u1"), ("DLC", "u1"), ("DataLength", "u1"),
                  ("Dir", "u1")]
BUS_GROUPS = {"CAN_DataFrame": (0, _DATA_FIELDS), "CAN_ErrorFrame": (FLAG_ERROR, _DATA_FIELDS),
              "CAN_RemoteFrame": (FLAG_REMOTE, _REMOTE_FIELDS)}
XCP_GROUP = "XCP_DAQ"
CRC_PROPERTY = "coldphase.crc32"  # header common property: JSON {column key: CRC-32}
_DTYPES = {kind: np.dtype([(f"{kind}.{name}", t) for name, t in fields]) for kind, (_, fields) in BUS_GROUPS.items()}


def _xcp_dtype(width: int) -> np.dtype:
    return np.dtype([(f"{XCP_GROUP}.EcuTime", "<i8"), (f"{XCP_GROUP}.DaqList", "<u2"),
                     (f"{XCP_GROUP}.Length", "<u2"), (f"{XCP_GROUP}.Packet", f"({max(width, 1)},)u1")])


class _Checksums(dict):
    """Running CRC-32 of each stored column ("GROUP/time", "GROUP/0", ...), over the bytes
    as stored. MDF carries no checksums: a flipped byte offset or block link reads other
    values without any error, so the converter stores these in the header and the
    reader recomputes them over what it read (``defaulted`` lists the bus-logging fields
    it did not find, which in a file of ours is damage too)."""

    def __init__(self) -> None:
        super().__init__()
        self.defaulted: list[str] = []

    def add(self, key: str, values: np.ndarray) -> None:
        self[key] = zlib.crc32(np.ascontiguousarray(values).view(np.uint8).data, self.get(key, 0))


class Mf4RunWriter(RunWriter):
    """Records into the MCAP journal; ``close()`` turns it into the .mf4 and removes it."""

    def __init__(self, path: Path, **kw: Any) -> None:
        super().__init__(path, **kw)
        self.journal = journal_path(self.path)
        if self.journal.exists():  # the data of a killed recording: never write over it
            raise BadInputError(f"{self.journal} is left from a recording that was not closed; "
                                f"`daq recover {self.path}` first")
        self._mcap = mcap_format.McapRunWriter(self.journal, **kw)
        self._closed = False

    @property
    def recording_path(self) -> Path:
        return self.journal

    def write_frames(self, batch: FrameBatch) -> None:
        self._mcap.write_frames(batch)

    def write_signals(self, batch: SignalBatch) -> None:
        self._mcap.write_signals(batch)

    def write_xcp(self, batch: XcpDaqBatch) -> None:
        self._mcap.write_xcp(batch)

    def write_event(self, time_ns: int, kind: str, detail: str) -> None:
        self._mcap.write_event(time_ns, kind, detail)

    def write_quality(self, quality: dict[str, Any]) -> None:
        self._mcap.write_quality(quality)

    def flush(self) -> None:
        self._mcap.flush()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._mcap.close()
        convert(self.journal, self.path)
        self.journal.unlink()  # only once the .mf4 is complete on disk


def _first_pass(scan: mcap_format.McapScan) -> tuple[int, int]:
    """What the MDF layout needs before the first batch: the earliest batch start of
    frames, signals and DAQ packets (the header time, so master times are >= 0;
    publish_time is a batch's first timestamp) and the longest DAQ packet (the width
    of the XCP group's byte array)."""
    topics: dict[int, str] = {}
    first, widest = None, 0
    for record in scan.records():
        if isinstance(record, Channel):
            topics[record.id] = record.topic
        elif isinstance(record, Message):
            topic = topics.get(record.channel_id, "")
            timed = topic in (mcap_format.FRAMES_TOPIC, mcap_format.XCP_TOPIC)
            if timed or topic.startswith(mcap_format.SIGNALS_PREFIX):
                first = record.publish_time if first is None else min(first, record.publish_time)
            if topic == mcap_format.XCP_TOPIC:
                try:
                    widest = max(widest, int(cdr.decode_xcp(record.data).length.max(initial=0)))
                except cdr.CdrError:
                    pass  # the second pass notes it
    return first or 0, widest


def convert(journal: Path, out: Path) -> Recovered:
    """Journal -> MDF 4, batch by batch (one asammdf ``extend`` per 10,000 frames, never
    per frame: ~800x faster, field notes), saved to a temporary file renamed over ``out``."""
    scan = mcap_format.McapScan(journal)
    builder = _Mf4Builder(*_first_pass(scan))
    collector = mcap_format.Collector(scan, on_frames=builder.frames, on_signals=builder.signals,
                                      on_xcp=builder.xcp)
    for record in scan.records():
        collector.add(record)
    run = collector.run_data()
    builder.finish(run)
    tmp = out.with_name(out.stem + ".tmp.mf4")  # asammdf gives what it saves an .mf4 suffix
    try:
        tmp = builder.mdf.save(tmp, overwrite=True, compression=COMPRESSION)
        with open(tmp, "rb+") as file:
            os.fsync(file.fileno())
        os.replace(tmp, out)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise DiskFullError(f"cannot write {out}: {os_reason(error)}; the journal {journal} is kept") from error
    finally:
        builder.mdf.close()
    return Recovered(out, collector.frame_count, collector.sample_count, already_closed=False, notes=run.notes)


class _Mf4Builder:
    """Fills an asammdf MDF group by group as journal batches arrive."""

    def __init__(self, origin_ns: int, xcp_width: int) -> None:
        self.origin_ns = origin_ns
        self.xcp_dtype = _xcp_dtype(xcp_width)
        self.mdf = MDF(version="4.10")
        self.mdf.header.start_time = _dt.datetime.fromtimestamp(origin_ns // 1000 / 1e6, _dt.timezone.utc)
        self.mdf.header.abs_time = origin_ns  # the setter above rounds to microseconds
        self.groups: dict[str, int] = {}
        self.pending: dict[str, list[tuple[np.ndarray, list[np.ndarray]]]] = {}
        self.checksums = _Checksums()

    def _seconds(self, stamps: np.ndarray) -> np.ndarray:
        return (stamps - self.origin_ns).astype(np.float64) / 1e9

    def _add(self, key: str, times: np.ndarray, columns: list[np.ndarray], first: Callable[[], object]) -> None:
        """Extend the group for ``key``, or create it with ``first()`` on its first batch."""
        self.checksums.add(f"{key}/time", times)
        for position, column in enumerate(columns):
            self.checksums.add(f"{key}/{position}", column)
        if key not in self.groups:
            first()
            self.groups[key] = len(self.mdf.groups) - 1
            return
        pending = self.pending.setdefault(key, [])
        pending.append((times, columns))
        if sum(len(t) for t, _ in pending) >= EXTEND_ROWS:
            self._extend(key)

    def _extend(self, key: str) -> None:
        """One asammdf ``extend`` for all pending batches of a group: each call costs
        ~35 us plus the copy, which at one flush a second adds up (5x at 2,000 rows)."""
        pending = self.pending.pop(key, [])
        if pending:
            times = np.concatenate([t for t, _ in pending])
            columns = [np.concatenate(parts) for parts in zip(*(c for _, c in pending))]
            self.mdf.extend(self.groups[key], [(times, None)] + [(c, None) for c in columns])

    def frames(self, batch: FrameBatch) -> None:
        kinds = np.where(batch.flags & FLAG_ERROR, 1, np.where(batch.flags & FLAG_REMOTE, 2, 0))
        for code, kind in enumerate(BUS_GROUPS):
            part = batch.take(kinds == code)
            if not len(part):
                continue
            records, times = _bus_records(kind, part), self._seconds(part.timestamp_ns)
            self._add(kind, times, [records], lambda: self.mdf.append(Signal(
                name=kind, samples=records, timestamps=times,
                source=SourceInformation(source_type=SOURCE_BUS, bus_type=BUS_TYPE_CAN))))

    def signals(self, batch: SignalBatch) -> None:
        times = self._seconds(batch.timestamp_ns)
        columns = [np.ascontiguousarray(batch.column(name)) for name in batch.names]  # integers in their own type
        units = batch.units or [""] * len(batch.names)
        self._add("raster " + batch.raster, times, columns, lambda: self.mdf.append(
            [Signal(samples=c, timestamps=times, name=n, unit=u) for c, n, u in zip(columns, batch.names, units)],
            acq_name=batch.raster, comment=f"ECU variables of the {batch.raster} raster", common_timebase=True))

    def xcp(self, batch: XcpDaqBatch) -> None:
        records = np.zeros(len(batch), self.xcp_dtype)
        records[f"{XCP_GROUP}.EcuTime"] = batch.ecu_time_ns
        records[f"{XCP_GROUP}.DaqList"] = batch.daq_list
        records[f"{XCP_GROUP}.Length"] = batch.length
        width = self.xcp_dtype[f"{XCP_GROUP}.Packet"].shape[0]
        records[f"{XCP_GROUP}.Packet"][np.arange(width)[None, :] < batch.length[:, None]] = batch.data
        times = self._seconds(batch.timestamp_ns)
        self._add(XCP_GROUP, times, [records], lambda: self.mdf.append(
            Signal(name=XCP_GROUP, samples=records, timestamps=times), acq_name=XCP_GROUP,
            comment="raw XCP DAQ packets (PID first) with the ECU time of their sample"))

    def finish(self, run: RunData) -> None:
        """Header comment, attachments: what the journal carried besides the batches."""
        for key in list(self.pending):
            self._extend(key)
        root = ET.Element("HDcomment")
        ET.SubElement(root, "TX").text = f"recorded by {run.metadata['recorder'].get('name', 'coldphase daq')}"
        common = ET.SubElement(root, "common_properties")
        self.checksums.add("header/abs_time", np.array([self.origin_ns], np.int64))
        properties = {**run.metadata["recorder"], "writer": LIBRARY, CRC_PROPERTY: json.dumps(self.checksums)}
        for key, value in properties.items():
            ET.SubElement(common, "e", name=key).text = value
        self.mdf.header.comment = ET.tostring(root, encoding="unicode")
        files = dict(run.attachments)
        files[EVENTS_NAME] = json.dumps(run.events).encode()
        files[QUALITY_NAME] = json.dumps(run.quality).encode()
        for name, data in files.items():
            self.mdf.attach(data, file_name=name, mime=MIME.get(name, "application/octet-stream"),
                            comment=name, compression=True)


def _bus_records(kind: str, batch: FrameBatch) -> np.ndarray:
    records = np.zeros(len(batch), _DTYPES[kind])
    flags = batch.flags

    def put(name: str, value: np.ndarray) -> None:
        records[f"{kind}.{name}"] = value

    put("BusChannel", batch.channel)
    put("ID", batch.arbitration_id)
    put("IDE", (flags & FLAG_EXTENDED) != 0)
    put("DLC", batch.dlc)
    put("DataLength", batch.lengths())
    put("Dir", (flags & FLAG_RX) == 0)  # ASAM: 0 = Rx, 1 = Tx
    if kind != "CAN_RemoteFrame":
        records[f"{kind}.DataBytes"][:, :batch.data.shape[1]] = batch.data
        put("EDL", (flags & FLAG_FD) != 0)
        put("BRS", (flags & FLAG_BRS) != 0)
        put("ESI", (flags & FLAG_ESI) != 0)
    return records


# ---- reading --------------------------------------------------------------------------

def read(path: Path) -> RunData:
    journal = journal_path(path)
    if not path.exists() and journal.exists():
        run = mcap_format.read(journal)
        run.complete = False
        run.notes.insert(0, f"recording was not closed: read its journal {journal.name}; "
                            f"`daq recover {path}` builds the .mf4")
        return run
    check_file(path)
    with _asammdf_quiet():
        failure, found = _read_quietly(path)
    if found is None:
        raise BadInputError(f"{path}: {failure}")
    return found


@contextlib.contextmanager
def _asammdf_quiet() -> Iterator[None]:
    """Keep asammdf's noise about a damaged file off the CLI's streams: it logs errors
    through its own stderr handler, prints debug dumps to stdout, and leaves half-built
    MDF objects whose ``__del__`` raises. We report the damage ourselves, in one line."""
    logger = logging.getLogger("asammdf")
    hook, was_disabled = sys.unraisablehook, logger.disabled
    sys.unraisablehook, logger.disabled = (lambda unraisable: None), True
    gc.freeze()  # the collection below then scans only what the read made: ~1 ms, not a whole heap's ~180 ms
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        gc.collect()  # finalize what a failed parse left while the hook is still silent
        gc.unfreeze()
        sys.unraisablehook, logger.disabled = hook, was_disabled


def _read_quietly(path: Path) -> tuple[str, RunData | None]:
    """(why it failed, None) or ("", the run); no exception escapes to keep asammdf's
    half-built objects from riding out on a traceback."""
    try:
        # Its id map costs a full pass we do not use. asammdf 8.8 reads process_bus_logging from its
        # keyword arguments, but its MdfKwargs TypedDict does not declare it.
        mdf = MDF(path, process_bus_logging=False)  # type: ignore[call-arg]  # see the comment above
    except Exception as error:  # noqa: BLE001 - asammdf raises anything on a damaged file
        return f"not a readable MDF file ({_why(error)})", None
    version = str(mdf.version)
    try:
        if version < "4":  # MDF 3 (older INCA and CANape): asammdf's own conversion, then read as MDF 4
            converted = mdf.convert("4.10")
            mdf.close()
            mdf = converted
        run = _read_mdf(mdf, path)
    except Exception as error:  # noqa: BLE001 - damaged blocks surface while reading data
        return f"damaged MDF {version} file ({_why(error)})", None
    finally:
        mdf.close()
    if version < "4":
        run.notes.append(f"MDF {version} file, read through asammdf's conversion to MDF 4.10")
    return "", run


def _why(error: Exception) -> str:
    text = str(error).splitlines()[0] if str(error) else ""
    return f"{type(error).__name__}: {text}"[:160] if text else type(error).__name__


def _groups(mdf: MDF) -> list[GroupV4]:
    """The file's groups, typed: asammdf types them as list[v3] | list[v4], but an MDF 3 file is
    converted to 4.10 before it is read (_read_quietly), so each is a v4 group."""
    return cast("list[GroupV4]", mdf.groups)


def _check_layout(mdf: MDF) -> list[str]:
    """Refuse channels that lie outside their record: asammdf's C record slicer reads
    past its buffer on such a file (a flipped byte offset) and takes the process down;
    and records larger than all the data their group stores. A record count beyond the
    stored data (a flipped count, or a writer that died) is cut to what is stored, with a
    note: asammdf would otherwise spend seconds on records that are not there."""
    notes = []
    for index, group in enumerate(_groups(mdf)):
        cg = group.channel_group
        record_bytes = cg.samples_byte_nr + cg.invalidation_bytes_nr
        sizes = [block.original_size for block in group.data_blocks]
        if None in sizes:  # asammdf types a block's size as optional; summing None would fail anyway
            raise ValueError(f"group {index} holds a data block of unknown size")
        stored = sum(size for size in sizes if size is not None)
        if group.data_blocks and record_bytes > stored:
            raise ValueError(f"group {index} claims records of {cg.samples_byte_nr} bytes but stores {stored} bytes")
        if (group.data_blocks and record_bytes and getattr(group, "sorted", True)
                and cg.cycles_nr * record_bytes > stored):
            notes.append(f"group {index} claims {cg.cycles_nr} records but stores {stored // record_bytes}: "
                         "read those (file damaged or not closed)")
            cg.cycles_nr = stored // record_bytes
        for channel in group.channels:
            if channel.channel_type in (3, 6):  # virtual channels occupy no bytes
                continue
            end = channel.byte_offset + -(-(channel.bit_offset + channel.bit_count) // 8)
            if end > cg.samples_byte_nr:
                raise ValueError(f"channel {channel.name!r} of group {index} lies outside its record")
    return notes


BUS_PREFIXES = ("CAN_", "LIN_", "FLX_", "ETH_", "MOST_")  # ASAM bus logging's event structures (LIN_Frame, ...)


def _logs_frames(names: list[str]) -> bool:
    """A bus-event group of raw bus logging: its channels are an event structure's members (``LIN_Frame.ID``).
    Signals decoded from a bus keep the flag too, under their own names, which hold no dot (a DBC name cannot)."""
    return any("." in name and name.startswith(BUS_PREFIXES) for name in names)


def _read_mdf(mdf: MDF, path: Path) -> RunData:
    notes = _check_layout(mdf)
    clamped = bool(notes)
    frames: list[FrameBatch] = []
    xcp: list[XcpDaqBatch] = []
    signals: dict[str, SignalBatch] = {}
    origin = int(mdf.header.abs_time)
    sums = _Checksums()
    sums.add("header/abs_time", np.array([origin], np.int64))
    for index, group in enumerate(_groups(mdf)):
        names = [channel.name for channel in group.channels]
        kind = next((k for k in BUS_GROUPS if k in names), None)
        bus_event = group.channel_group.flags & FLAG_CG_BUS_EVENT
        if kind is not None and bus_event:
            frames.append(_read_bus_group(mdf, index, kind, origin, sums, notes))
        elif XCP_GROUP in names:
            xcp.append(_read_xcp_group(mdf, index, origin, sums))
        elif bus_event and _logs_frames(names):  # LIN, FlexRay, Ethernet logging: not CAN frames, no raster
            if group.channel_group.cycles_nr:
                notes.append(f"group {index} logs another bus ({names[1] if len(names) > 1 else 'unnamed'}): "
                             f"its {group.channel_group.cycles_nr} records are not read")
        elif kind is None:  # a raster; or signals a tool decoded from the bus (asammdf's extract_bus_logging and
            batch = _read_signal_group(mdf, index, origin, sums, notes)  # CANape keep the bus-event flag on them)
            if batch is not None:  # CANape names groups by their rate: two "10 ms" groups are two rasters
                key = _unique(signals, batch.raster)
                signals[key] = batch if key == batch.raster else dataclasses.replace(batch, raster=key)
    attachments = _attachments(mdf, notes)
    test_toml = attachments[TEST_NAME].decode() if TEST_NAME in attachments else None
    test = {}
    try:
        test = parse_test_toml(test_toml, "embedded test metadata")
    except BadInputError as error:
        notes.append(str(error))
    recorder = _header_properties(mdf)
    intact = _verify(recorder.pop(CRC_PROPERTY, None), sums, notes, edits_in_history(mdf))
    metadata = {"recorder": recorder, "test_toml": test_toml, "test": test}
    journal = journal_path(path)
    if journal.exists():
        notes.append(f"a journal {journal.name} is left beside the file (close was interrupted after saving)")
    return RunData(_merge(frames), signals, _json(attachments.pop(EVENTS_NAME, None), [], notes),
                   _json(attachments.pop(QUALITY_NAME, None), {}, notes), metadata, attachments,
                   xcp=concat_xcp(xcp), complete=intact and not clamped, notes=notes)


def _verify(stored: str | None, sums: _Checksums, notes: list[str], edits: list[str]) -> bool:
    """Compare the converter's CRCs with what was read; files from other tools have none. ``edits``: what the
    file's history says was done to it after recording (a cut, a conversion): then the CRCs cannot vouch for it,
    and a mismatch is what the edit did, not damage."""
    if stored is None:
        return True
    try:
        expected = json.loads(stored)
        bad = sorted({key.split("/")[0] for key, crc in expected.items() if sums.get(key) != crc}
                     | {name.split(".")[0] for name in sums.defaulted})
    except (ValueError, AttributeError):
        notes.append("the file's CRC record is damaged: its data cannot be verified")
        return False
    if bad and edits:
        notes.append(f"changed after recording ({edits[-1]}, in the file's history): the recorder's checksums "
                     f"no longer vouch for {', '.join(bad)}")
        return True
    if bad:
        notes.append(f"{', '.join(bad)}: the stored data fails its CRC (file damaged): values may be wrong")
    return not bad


# What the recorder's own MDF writer (asammdf's attach and save) puts in the file history.
OWN_HISTORY = ("Added new embedded attachment from ", "updated")


def edits_in_history(mdf: MDF) -> list[str]:
    """The file-history entries (FH blocks) the recorder did not write: "Cut from 0.5s to 1.0s (asammdf
    8.8.35)", or another tool's save."""
    edits = []
    for entry in getattr(mdf, "file_history", []):
        try:
            root = ET.fromstring(str(entry.comment))
        except ET.ParseError:
            continue
        text = (root.findtext("TX") or "").strip()
        if text and not text.startswith(OWN_HISTORY):
            tool = " ".join(t for t in (root.findtext("tool_id"), root.findtext("tool_version")) if t)
            edits.append(f"{text} ({tool})" if tool else text)
    return edits


CLOCK_STEP_BACK_NS = 1_000_000_000  # as postproc.pipeline.load's BACKWARD_LIMIT_S: further back is a clock set back


def _merge(frames: list[FrameBatch]) -> FrameBatch:
    """Data, error and remote groups back into one batch in time order (stable: ties keep group order).

    A clock set back inside a group starts a new epoch there, and the sort never moves a frame
    across one: merging the groups must not hide the step from the loader, which reports it."""
    merged = FrameBatch.concat(frames)
    if len(frames) > 1:
        epochs = np.concatenate([np.concatenate(([0], np.cumsum(np.diff(f.timestamp_ns) < -CLOCK_STEP_BACK_NS)))
                                 if len(f) else np.zeros(0, np.int64) for f in frames])
        merged = merged.take(np.lexsort((merged.timestamp_ns, epochs)))
    return merged


def _times(mdf: MDF, index: int, origin: int, sums: _Checksums, key: str) -> np.ndarray:
    seconds = np.asarray(mdf.get_master(index), dtype=np.float64)
    sums.add(f"{key}/time", seconds)
    return origin + np.rint(seconds * 1e9).astype(np.int64)


def _fields(mdf: MDF, index: int, kind: str,
            sums: _Checksums) -> tuple[Callable[[str], mdf_physical.Physical | None], np.ndarray | None]:
    """A getter of one bus-logging field, physical through the field's own conversion: CANedge
    stores BusChannel, IDE and Dir as virtual channels whose value is their conversion's (the raw
    value of a virtual channel is the record index), and DataLength through a DLC table. The
    structure channel (``CAN_DataFrame``) holds them all, so one read decodes the group once
    instead of once per field; writers that store the fields only as loose channels are read
    field by field. Also the records the file marks invalid (the structure's invalidation bit), or None:
    read with them, so that every field keeps the group's time stamps."""
    invalid = None
    try:
        signal = mdf.get(kind, group=index, raw=True, ignore_invalidation_bits=True)
    except Exception:  # noqa: BLE001 - asammdf raises MdfException and others for a missing channel
        whole = None
    else:
        whole = signal.samples
        invalid = mdf_columns.invalid_samples(signal, len(whole))
        sums.add(f"{kind}/0", whole)
    layout = {name for name, _ in BUS_GROUPS[kind][1]}
    channels = {channel.name: channel for channel in mdf.groups[index].channels}

    def get(name: str) -> mdf_physical.Physical | None:
        full = f"{kind}.{name}"
        if whole is not None and whole.dtype.names and full in whole.dtype.names:
            raw = whole[full]
        else:
            try:
                raw = mdf.get(full, group=index, raw=True, ignore_invalidation_bits=True).samples
            except Exception:  # noqa: BLE001
                if name in layout:  # absent though the layout has it
                    sums.defaulted.append(full)
                return None
        channel = channels.get(full)
        if channel is None or channel.conversion is None or raw.ndim != 1 or raw.dtype.kind not in "biuf":
            return mdf_physical.Physical(raw, None)
        return mdf_physical.physical(channel.conversion, raw)

    return get, invalid


def _read_bus_group(mdf: MDF, index: int, kind: str, origin: int, sums: _Checksums, notes: list[str]) -> FrameBatch:
    """One ASAM bus-logging group as frames, whoever wrote it (our writer, python-can,
    CANape, INCA, CANedge); fields a writer left out get their ASAM defaults. A record the file
    marks invalid is no frame (as python-can's MF4Reader and asammdf's GUI leave it out), with a note."""
    stamps = _times(mdf, index, origin, sums, kind)
    n = stamps.size
    field, invalid = _fields(mdf, index, kind, sums)

    def column(name: str, default: int = 0) -> np.ndarray:
        values = field(name)
        return np.full(n, default, np.int64) if values is None else _integers(values.numbers)

    raw_id = column("ID")
    ide = field("IDE")
    extended = (raw_id >> 31) & 1 if ide is None else _integers(ide.numbers)
    flags = (_bit(extended, FLAG_EXTENDED) | _bit(column("EDL"), FLAG_FD) | _bit(column("BRS"), FLAG_BRS)
             | _bit(column("ESI"), FLAG_ESI) | _received(field("Dir"), n) * FLAG_RX | BUS_GROUPS[kind][0])
    length = column("DataLength")
    dlc_values = field("DLC")
    dlc = _length_to_dlc(length) if dlc_values is None else _integers(dlc_values.numbers).astype(np.uint8)
    flags = flags.astype(np.uint8)
    data = np.zeros((n, 64 if np.any(flags & FLAG_FD) else 8), np.uint8)
    if kind != "CAN_RemoteFrame":
        payload_field = field("DataBytes")
        payload = _payload_table(None if payload_field is None else payload_field.numbers, n)
        width = min(data.shape[1], payload.shape[1])
        data[:, :width] = payload[:, :width]
        # Only the bytes the DLC covers, zeros after, as in every FrameBatch: writers pad
        # differently, and error frames carry no payload in our records.
        data[np.arange(data.shape[1])[None, :] >= payload_lengths(dlc, flags)[:, None]] = 0
    batch = FrameBatch(stamps, column("BusChannel").astype(np.uint8), (raw_id & 0x1FFFFFFF).astype(np.uint32),
                       flags, dlc, data)
    if invalid is None:
        return batch
    notes.append(f"{kind}: {int(invalid.sum())} of {n} records the file marks invalid (MDF invalidation bits) are "
                 "not read as frames")
    return batch.take(~invalid)


def _bit(values: np.ndarray, flag: int) -> np.ndarray:
    """A one-bit field as its flag: a value other than 0 or 1 must not set other flags' bits."""
    return (values != 0) * flag


def _integers(values: np.ndarray) -> np.ndarray:
    """A field's physical values as int64 (a conversion gives floats: 2.0 for bus channel 2)."""
    values = np.asarray(values)
    return np.rint(values).astype(np.int64) if values.dtype.kind == "f" else values.astype(np.int64)


def _received(direction: mdf_physical.Physical | None, n: int) -> np.ndarray:
    """ASAM Dir: 0 = Rx, 1 = Tx; through a text table, "Rx" and "Tx"; absent: received."""
    if direction is None:
        return np.ones(n, np.int64)
    if direction.texts is not None:
        return (np.char.strip(direction.texts) == "Rx").astype(np.int64)
    return (_integers(direction.numbers) == 0).astype(np.int64)


def _read_xcp_group(mdf: MDF, index: int, origin: int, sums: _Checksums) -> XcpDaqBatch:
    records = mdf.get(XCP_GROUP, group=index, raw=True).samples
    sums.add(f"{XCP_GROUP}/0", records)
    length = records[f"{XCP_GROUP}.Length"].astype(np.uint16)
    table = records[f"{XCP_GROUP}.Packet"]
    packets = table[np.arange(table.shape[1])[None, :] < length[:, None]]
    return XcpDaqBatch(_times(mdf, index, origin, sums, XCP_GROUP), records[f"{XCP_GROUP}.EcuTime"].astype(np.int64),
                       records[f"{XCP_GROUP}.DaqList"].astype(np.uint16), length, packets.astype(np.uint8))


def _length_to_dlc(length: np.ndarray) -> np.ndarray:
    return np.searchsorted(DLC_TO_LENGTH, np.minimum(length, 64)).astype(np.uint8)


def _payload_table(values: np.ndarray | None, n: int) -> np.ndarray:
    """DataBytes as an (n, width) uint8 table, from a fixed byte array or a VLSD column."""
    if values is None:
        return np.zeros((n, 0), np.uint8)
    values = np.asarray(values)
    if values.dtype == np.uint8 and values.ndim == 2:
        return values
    if values.dtype.kind in "SV":  # fixed-size bytes per record
        return np.frombuffer(values.tobytes(), np.uint8).reshape(n, values.dtype.itemsize)
    # Variable length (object array of bytes): one join, then a vectorised scatter.
    sizes = np.fromiter(map(len, values), np.int64, n)
    table = np.zeros((n, int(sizes.max(initial=0))), np.uint8)
    table[np.arange(table.shape[1])[None, :] < sizes[:, None]] = np.frombuffer(b"".join(values), np.uint8)
    return table


def _read_signal_group(mdf: MDF, index: int, origin: int, sums: _Checksums, notes: list[str]) -> SignalBatch | None:
    """One raster's channels, physical through the file's own conversions (mdf_physical.py), a channel array's
    elements each a column, samples the file marks invalid absent (mdf_columns.py)."""
    group = _groups(mdf)[index]
    acq_name = getattr(group.channel_group, "acq_name", "") or f"group{index}"
    master = mdf.masters_db.get(index)
    raster = _RasterColumns()
    unread: list[str] = []
    names = {channel.name for channel in group.channels}
    skipped = mdf_columns.asammdf_elements(group) | {master}
    for position, channel in enumerate(group.channels):
        if position in skipped:
            continue
        # every sample with its invalidation bits: asammdf's default drops the invalid ones, and the columns
        # would no longer share the group's time stamps (the file was refused as damaged)
        signal = mdf.get(group=index, index=position, raw=True, ignore_invalidation_bits=True)
        read = mdf_columns.channel_columns(signal, channel, names - {channel.name})
        if read.unread:
            unread.append(f"{channel.name} ({read.unread})")
        for column in read.columns:
            sums.add(f"raster {acq_name}/{len(raster.columns)}", column.raw)  # as stored: our own files convert nothing
            raster.add(column, mdf_physical.unit(channel), notes)
    if unread:
        notes.append(f"raster {acq_name}: not read, no numbers a raster can use: {_first_few(unread, '; ')}")
    if raster.invalid:
        notes.append(f"raster {acq_name}: samples the file marks invalid (MDF invalidation bits) read as absent: "
                     + _first_few([f"{name} {count} of {total}" for name, count, total in raster.invalid], ", "))
    if not raster.names:
        return None
    return SignalBatch(acq_name, raster.names, _times(mdf, index, origin, sums, f"raster {acq_name}"),
                       np.column_stack(raster.columns), raster.units, raster.exact, raster.texts)


UNREAD_NAMED = 5  # channels a note names before it counts the rest


def _first_few(items: list[str], separator: str) -> str:
    more = len(items) - UNREAD_NAMED
    return separator.join(items[:UNREAD_NAMED]) + (f"{separator}and {more} more" if more > 0 else "")


class _RasterColumns:
    """A raster's columns as they are read: names made unique, physical values, integers and texts kept."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.units: list[str] = []
        self.columns: list[np.ndarray] = []
        self.exact: dict[str, np.ndarray] = {}
        self.texts: dict[str, np.ndarray] = {}
        self.invalid: list[tuple[str, int, int]] = []  # (name, samples marked invalid, samples)

    def add(self, column: mdf_columns.Column, unit: str, notes: list[str]) -> None:
        # MDF 2 cuts names to 31 characters, so two channels of a group can share one: the second gets "#2".
        name = _unique_name(self.names, column.name)
        value = column.value
        if value.failure:
            notes.append(f"{column.name}: its conversion cannot be applied ({value.failure}): raw values read")
        numbers = value.numbers.astype(np.float64)
        if column.invalid is not None:
            numbers[column.invalid] = np.nan
            self.invalid.append((name, int(column.invalid.sum()), numbers.size))
        self.names.append(name)
        self.units.append(unit)
        self.columns.append(numbers)
        if value.numbers.dtype.kind in "iu" and column.invalid is None:  # an integer as the ECU had it, or its
            self.exact[name] = value.numbers.astype(value.numbers.dtype.newbyteorder("="))  # code in a text table
        if value.texts is not None:
            texts = value.texts
            if column.invalid is not None:
                texts = texts.copy()
                texts[column.invalid] = ""
            self.texts[name] = texts


def _unique_name(names: list[str], name: str) -> str:
    suffix, candidate = 2, name
    while candidate in names:
        candidate, suffix = f"{name}#{suffix}", suffix + 1
    return candidate


def _unique(existing: dict[str, SignalBatch], key: str) -> str:
    suffix, candidate = 2, key
    while candidate in existing:
        candidate, suffix = f"{key}#{suffix}", suffix + 1
    return candidate


def _attachments(mdf: MDF, notes: list[str]) -> dict[str, bytes]:
    files = {}
    for position in range(len(mdf.attachments)):
        try:
            data, file_path, _ = mdf.extract_attachment(position)
        except Exception as error:  # noqa: BLE001
            notes.append(f"attachment {position} is unreadable ({_why(error)}): skipped")
            continue
        if isinstance(data, (bytes, bytearray)) and data:
            files[Path(file_path).name] = bytes(data)
    return files


def _header_properties(mdf: MDF) -> dict[str, str]:
    try:
        root = ET.fromstring(mdf.header.comment)
    except ET.ParseError:
        return {}
    return {e.attrib["name"]: e.text or "" for e in root.iter("e") if "name" in e.attrib}


def _json(data: bytes | None, default: Any, notes: list[str]) -> Any:
    if data is None:
        return default
    try:
        return json.loads(data)
    except ValueError:
        notes.append("an embedded JSON attachment is damaged: ignored")
        return default


def recover(path: Path, out: Path | None) -> Recovered:
    """Build the .mf4 from the journal a killed recorder left; the journal goes once it is done."""
    target = path.with_name(path.name[: -len(JOURNAL_SUFFIX)]) if path.name.endswith(JOURNAL_SUFFIX) else path
    journal = journal_path(target)
    if not journal.exists():
        if target.exists():
            read(target)  # raises BadInputError if it is not a readable MDF
            return Recovered(target, 0, 0, already_closed=True, notes=[])
        raise BadInputError(f"{target}: no such file and no journal {journal.name} beside it")
    destination = out or target
    result = convert(journal, destination)
    if destination == target:
        journal.unlink()
    return result
