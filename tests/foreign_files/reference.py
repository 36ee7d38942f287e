"""What the reference libraries read from a foreign file, and how much of it coldphase reads the same.

asammdf's ``MDF.get()`` (conversion applied) is the reference for MDF channels; python-can's
``can.io.MF4Reader`` for the frames of MDF bus logging (issue 26). Both are read here value by
value, slowly and plainly (python-can builds one ``can.Message`` per frame), so that the
columnar reader in ``coldphase/runfile/mf4_format.py`` is checked against code that shares
nothing with it but asammdf's block parser.

Run ``python -m tests.foreign_files.reference [FILE ...]`` for the per-file counts (every shared
MDF file without arguments).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from coldphase.records import (DLC_TO_LENGTH, FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE,
                               FLAG_RX, FrameBatch)
from coldphase.runfile import RunData, read_run
from tests.helpers.paths import SHARED, SHARED_ENV

FOREIGN = SHARED / "data" / "foreign"
TIME_TOLERANCE_NS = 1_000  # python-can's float seconds hold ~0.2 us at today's epoch: compare to 1 us
TEXT_KINDS = "SUO"


def require_foreign() -> Path:
    """The shared foreign files' folder, or a skip that says why (users have no ../shared)."""
    if not (FOREIGN / "MANIFEST.tsv").is_file():
        pytest.skip(f"needs the shared foreign files in {FOREIGN} (../shared beside the clone, or ${SHARED_ENV})")
    return FOREIGN


def mdf_files(suffixes: tuple[str, ...] = (".mdf", ".mf4")) -> list[Path]:
    return sorted(p for p in FOREIGN.rglob("*") if p.suffix.lower() in suffixes) if FOREIGN.is_dir() else []


# ---- channels against asammdf -------------------------------------------------------------------

@dataclass
class ChannelCount:
    numeric: int = 0
    numeric_equal: int = 0
    text: int = 0
    text_equal: int = 0
    wrong: list[str] = field(default_factory=list)


def _texts(samples: np.ndarray) -> list[str]:
    return [v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v) for v in samples.tolist()]


def _ours(run: RunData) -> dict[str, list[tuple[np.ndarray, np.ndarray, str, np.ndarray | None]]]:
    """Channel name -> [(times ns, physical column, unit, texts or None)] over every raster."""
    out: dict[str, list] = {}
    for batch in run.signals.values():
        for k, name in enumerate(batch.names):
            base = re.sub(r"#\d+$", "", name)  # the reader's "#2" for a name MDF 2 cut to one of another
            out.setdefault(base, []).append((batch.timestamp_ns, batch.column(name), batch.units[k],
                                             getattr(batch, "texts", {}).get(name)))
    return out


def _reference_unit(channel) -> str:
    """The MDF rule: the channel's unit, else its conversion's (a text table has no unit)."""
    conversion = channel.conversion
    numeric = conversion is None or conversion.conversion_type not in _TEXT_CONVERSIONS[_version(channel)]
    return channel.unit or (getattr(conversion, "unit", "") if numeric and conversion is not None else "") or ""


# asammdf's conversion types that give texts: MDF 4 value/range-to-text, bitfield; MDF 3 formula-free tables.
_TEXT_CONVERSIONS = {4: {7, 8, 10, 11}, 3: {11, 12}}


def _version(channel) -> int:
    return 4 if type(channel).__module__.endswith("v4_blocks") else 3


def _match(name: str, signal, ours: dict, origin: int, unit: str) -> str:
    """"" if one of our columns of that name holds asammdf's values at its times, else why not. A sample the
    file marks invalid (its invalidation bit) is expected absent (NaN)."""
    want = signal.samples
    invalid = getattr(signal, "invalidation_bits", None)
    times = origin + np.rint(np.asarray(signal.timestamps, np.float64) * 1e9).astype(np.int64)
    candidates = ours.get(name.split("\\")[0], [])
    if not candidates:
        return "not read"
    why = "other times"
    for stamps, column, our_unit, texts in candidates:
        if len(stamps) != len(times) or np.any(np.abs(stamps - times) > TIME_TOLERANCE_NS):
            continue
        if want.dtype.kind in TEXT_KINDS:
            got_equal = texts is not None and list(texts) == _texts(want)
            why = "" if got_equal else f"texts {None if texts is None else list(texts[:3])} for {_texts(want[:3])}"
        else:
            expected = want.astype(np.float64)
            if invalid is not None:
                expected[np.asarray(invalid, bool)] = np.nan
            got_equal = np.array_equal(np.asarray(column, np.float64), expected, equal_nan=True)
            why = "" if got_equal else f"values {np.asarray(column[:3]).tolist()} for {expected[:3].tolist()}"
        if not why and our_unit != unit:
            why = f"unit {our_unit!r} for {unit!r}"
        if not why:
            return ""
    return why


def _elements(name: str, signal) -> list[tuple[str, object]]:
    """A channel array (asammdf's record whose first field is the array, named as the channel) as one plain
    signal per element, named as an A2L element (``KF2[3][7]``); any other channel as itself."""
    from asammdf import Signal

    samples = signal.samples
    if not (samples.dtype.names and samples.dtype.names[0] == name and samples.dtype.fields[name][0].shape):
        return [(name, signal)]
    array = samples[name]
    return [(name.split("\\")[0] + "".join(f"[{i}]" for i in index),
             Signal(np.ascontiguousarray(array[(slice(None), *index)]), signal.timestamps, name=name,
                    invalidation_bits=signal.invalidation_bits))
            for index in np.ndindex(*array.shape[1:])]


def channels_against_asammdf(path: Path, run: RunData | None = None) -> ChannelCount:
    """Every numeric or text-converted channel asammdf reads from ``path``, checked in ours. A channel array's
    reference is its record (each element), not the element channels asammdf adds after it: those take the
    dimensions in the wrong order on a row-oriented array that is not square (coldphase/runfile/mdf_columns.py)."""
    from asammdf import MDF
    from asammdf.blocks.v4_constants import FLAG_CG_BUS_EVENT

    run = read_run(path) if run is None else run
    ours = _ours(run)
    count = ChannelCount()
    with MDF(path) as mdf:
        origin = int(mdf.header.start_time.timestamp() * 1e6) * 1000
        for index, group in enumerate(mdf.groups):
            if mdf.version >= "4.00" and group.channel_group.flags & FLAG_CG_BUS_EVENT:
                continue  # bus logging: its frames are compared with python-can's, not as channels
            master = mdf.masters_db.get(index)
            seen: set[int] = set()
            for position, channel in enumerate(group.channels):
                copy = channel.address in seen  # asammdf's element channel of an array: its block, copied
                seen.add(channel.address)
                if position == master or copy or channel.name.split(".")[0] in _BUS_FIELDS:
                    continue
                stored = mdf.get(group=index, index=position, raw=True).samples
                for name, signal in _elements(channel.name, mdf.get(group=index, index=position)):
                    text = signal.samples.dtype.kind in TEXT_KINDS
                    if signal.samples.ndim != 1 or signal.samples.dtype.names or stored.dtype.kind in TEXT_KINDS:
                        continue  # structures, byte arrays and plain strings are not channels of a raster
                    why = _match(name, signal, ours, origin, _reference_unit(channel))
                    count.text += text
                    count.numeric += not text
                    count.text_equal += text and not why
                    count.numeric_equal += not text and not why
                    if why:
                        count.wrong.append(f"{name}: {why}")
    return count


_BUS_FIELDS = {"CAN_DataFrame", "CAN_ErrorFrame", "CAN_RemoteFrame", "LIN_Frame"}


# ---- frames against python-can --------------------------------------------------------------------

def python_can_frames(path: Path) -> FrameBatch:
    """python-can's MF4Reader's messages as a FrameBatch, one message at a time."""
    import can

    rows = []
    reader = can.io.MF4Reader(str(path))
    try:
        for m in reader:
            flags = (FLAG_EXTENDED * m.is_extended_id | FLAG_REMOTE * m.is_remote_frame | FLAG_ERROR * m.is_error_frame
                     | FLAG_FD * m.is_fd | FLAG_BRS * m.bitrate_switch | FLAG_ESI * m.error_state_indicator
                     | FLAG_RX * m.is_rx)
            rows.append((round(m.timestamp * 1e9), int(m.channel or 0), m.arbitration_id, flags, m.dlc, bytes(m.data)))
    finally:
        reader.stop()
    data = np.zeros((len(rows), 64), np.uint8)
    for k, row in enumerate(rows):
        data[k, :len(row[5])] = np.frombuffer(row[5], np.uint8)

    def column(i: int, dtype: type) -> np.ndarray:
        return np.array([r[i] for r in rows], dtype)

    lengths = column(4, np.int64)
    fd = (column(3, np.uint8) & FLAG_FD) != 0
    dlc = np.where(fd, np.searchsorted(DLC_TO_LENGTH, lengths), lengths)  # python-can's dlc is the length
    return FrameBatch(column(0, np.int64), column(1, np.uint8), column(2, np.uint32), column(3, np.uint8),
                      dlc.astype(np.uint8), data)


_FLAG_NAMES = {FLAG_EXTENDED: "extended", FLAG_REMOTE: "remote", FLAG_ERROR: "error", FLAG_FD: "fd",
               FLAG_BRS: "brs", FLAG_ESI: "esi", FLAG_RX: "rx"}


def frames_equal(ours: FrameBatch, theirs: FrameBatch) -> tuple[int, int, list[str]]:
    """(frames equal, python-can's frame count, what differs): id, each flag, channel, payload, time to 1 us.

    Both sides sorted by (time, channel, id, payload) first: python-can merges its groups by time
    with heapq, which orders ties differently from our stable merge."""
    def order(b: FrameBatch) -> FrameBatch:
        keys = [b.data[:, k] for k in reversed(range(b.data.shape[1]))]
        return b.take(np.lexsort((*keys, b.arbitration_id, b.channel, b.timestamp_ns // TIME_TOLERANCE_NS)))

    if len(ours) != len(theirs):
        return 0, len(theirs), [f"{len(ours)} frames for python-can's {len(theirs)}"]
    a, b = order(ours), order(theirs)
    width = max(a.data.shape[1], b.data.shape[1])

    def pad(d: np.ndarray) -> np.ndarray:
        return np.pad(d, ((0, 0), (0, width - d.shape[1])))

    checks = {"time": np.abs(a.timestamp_ns - b.timestamp_ns) <= TIME_TOLERANCE_NS,
              "id": a.arbitration_id == b.arbitration_id, "channel": a.channel == b.channel,
              "payload": np.all(pad(a.data) == pad(b.data), axis=1) & (a.lengths() == b.lengths())}
    checks.update({name: (a.flags & bit) == (b.flags & bit) for bit, name in _FLAG_NAMES.items()})
    equal = np.logical_and.reduce(list(checks.values()))
    wrong = [f"{name}: {int((~ok).sum())} frames differ" for name, ok in checks.items() if not ok.all()]
    return int(equal.sum()), len(theirs), wrong


def main(argv: list[str]) -> int:
    files = [Path(a) for a in argv] or mdf_files()
    for path in files:
        run = read_run(path)
        line = f"{path.relative_to(FOREIGN) if path.is_relative_to(FOREIGN) else path}:"
        if run.signals:
            count = channels_against_asammdf(path, run)
            line += (f" numeric channels {count.numeric_equal}/{count.numeric} equal asammdf,"
                     f" text channels {count.text_equal}/{count.text}")
        if len(run.frames):
            equal, total, wrong = frames_equal(run.frames, python_can_frames(path))
            line += f" frames {equal}/{total} equal python-can" + (f" ({'; '.join(wrong)})" if wrong else "")
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
