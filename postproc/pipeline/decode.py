"""Raw frames -> physical signals through the DBC, with the contract's quality checks.

Vectorized per message: all frames of one id are checked and decoded at once with
numpy (``coldphase.codec``), never one cantools call per frame (~430k frames/s, field
notes; an hour of bus would take minutes). Each message takes the frames of its id on its
bus channel (``coldphase.dbcs``: the run's DBC, or the user's ``--dbc`` per channel). Frames
with a wrong DLC or checksum (the contract's rule, on the project's DBC only) are counted,
by why, and dropped before decoding; alive-counter jumps count lost frames; a silence of
more than ``GAP_S`` (key-off, a recorder stop) is a gap, not a loss.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from cantools.database.can import Database, Message, Signal

from coldphase.codec import decodable, decode_signal, extract_raw, refusals, selected
from coldphase.dbcs import Bound, Databases
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FrameBatch, SignalBatch, payload_lengths
from postproc import names
from postproc.pipeline.types import GAP_S, Decoded, FrameQuality, MessageQuality, Series

CHECKSUM_SUFFIX = "_Checksum"
COUNTER_SUFFIX = "_Counter"


def frames_sentence(frames: int, quality: FrameQuality, origin: str) -> str:
    """What a run's frames gave: how many, how many decoded with ``origin``, the ids of the rest."""
    used = sum(m.frames for m in quality.messages)
    ids = sorted(quality.unknown_ids, key=lambda i: quality.unknown_ids[i], reverse=True)
    shown = ", ".join(f"0x{i:X}" for i in ids[:5]) + (" ..." if len(ids) > 5 else "")
    if not used:
        return (f"none of its {frames} CAN frames ({len(ids)} ids: {shown or 'none'}) is a message of {origin}: "
                "another vehicle's log? give its database with --dbc FILE")
    valid = sum(m.valid for m in quality.messages)
    return (f"{used} of its {frames} CAN frames are messages of {origin} ({valid} passed the checks)"
            + (f", {len(ids)} ids are not ({shown})" if ids else ""))


def _dbc_kind(signal: Signal) -> str:
    if signal.length == 1:
        return "boolean"
    if signal.choices or (signal.length <= 4 and signal.scale == 1):
        return "state"
    return "continuous"


def _checksum_ok(word: np.ndarray, frame_id: int, signal: Signal, scratch: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Contract: checksum byte = (sum of the bytes before it + low byte of the id) mod 256.

    The byte sum folds byte lanes of the u64 payloads (a few whole-column operations,
    not a reduction per row), in place in two scratch columns: a long log must not
    allocate (and page-fault) a fresh column for every step."""
    total, odd = scratch
    byte = signal.start // 8
    np.bitwise_and(word, np.uint64((1 << (8 * byte)) - 1), out=total)
    np.right_shift(total, np.uint64(8), out=odd)
    odd &= np.uint64(0x00FF00FF00FF00FF)
    total &= np.uint64(0x00FF00FF00FF00FF)
    total += odd  # four 16-bit lane sums
    np.right_shift(total, np.uint64(16), out=odd)
    total += odd
    np.right_shift(total, np.uint64(32), out=odd)
    total += odd
    total += np.uint64(frame_id & 0xFF)
    total &= np.uint64(0xFF)
    np.right_shift(word, np.uint64(8 * byte), out=odd)
    odd &= np.uint64(0xFF)
    return odd == total


def _in_word(signal: Signal) -> bool:
    return signal.byte_order == "little_endian" and not signal.is_float and signal.start + signal.length <= 64


def _raw(word: np.ndarray, payload: Callable[[], np.ndarray], signal: Signal,
         scratch: np.ndarray | None = None) -> np.ndarray:
    """Raw integer value (sign applied) of one signal in every frame, as int64 (in ``scratch`` if given)."""
    if not _in_word(signal):
        return extract_raw(payload(), signal).astype(np.int64)
    raw = np.right_shift(word, np.uint64(signal.start), out=scratch)
    if signal.length < 64:
        raw &= np.uint64((1 << signal.length) - 1)
    if signal.is_signed and signal.length < 64:
        raw <<= np.uint64(64 - signal.length)  # the sign bit to bit 63, then back arithmetically
        return np.right_shift(raw.view(np.int64), np.int64(64 - signal.length), out=raw.view(np.int64))
    return raw.view(np.int64)


def _physical(word: np.ndarray, payload: Callable[[], np.ndarray], signal: Signal, scratch: np.ndarray) -> np.ndarray:
    """Physical values of one signal. Intel integers inside the first 8 bytes come straight
    from the payload's u64 (one shift and mask); anything else goes through ``coldphase.codec``
    on the frames x bytes table ``payload()``."""
    if not _in_word(signal):
        return decode_signal(payload(), signal)
    raw = _raw(word, payload, signal, scratch)
    # an unsigned 64-bit one stays >= 0 (uint64 converts slower than int64: only where the top bit is data)
    values = (raw.view(np.uint64) if signal.length == 64 and not signal.is_signed else raw).astype(np.float64)
    if signal.scale != 1:
        values *= float(signal.scale)
    if signal.offset != 0:
        values += float(signal.offset)
    return values


def _lost_and_gaps(time_s: np.ndarray, counter: np.ndarray | None, counter_bits: int, period_s: float | None,
                   invalid_between: np.ndarray | int) -> tuple[int, list[tuple[float, float]]]:
    """Frames lost between consecutive valid frames; silences longer than GAP_S are gaps, not loss.

    A counter counts the frames missing modulo its range; the elapsed time says how many
    whole turns of it went by as well, so a dropout of 20 frames on a 4-bit counter
    counts 20, not 4. Without a counter, the message's period says how many a pause
    missed. Frames that arrived but were invalid (``invalid_between`` each pair) are
    counted as invalid, not again as lost.
    """
    if time_s.size < 2:
        return 0, []
    dt = np.diff(time_s)
    gap_rows = np.flatnonzero(dt > GAP_S)
    gaps = [(float(time_s[k]), float(dt[k])) for k in gap_rows]
    if counter is not None:
        modulus = 1 << counter_bits
        missing = (np.diff(counter) - 1) & (modulus - 1)
        if period_s:
            long = np.flatnonzero((dt > 0.5 * modulus * period_s) & (dt <= GAP_S))
            by_time = np.rint(dt[long] / period_s) - 1.0
            missing[long] += (np.maximum(np.rint((by_time - missing[long]) / modulus), 0) * modulus).astype(np.int64)
    elif period_s:
        missing = np.where(dt > 1.5 * period_s, np.rint(dt / period_s) - 1.0, 0.0)
    else:
        return 0, gaps
    lost = np.maximum(missing - invalid_between, 0)
    lost[gap_rows] = 0
    return int(lost.sum()), gaps


def _words(data: np.ndarray) -> np.ndarray:
    """The first 8 payload bytes of each frame as one little-endian u64 (gathering 8-byte
    words by row is several times faster than gathering rows of a byte table)."""
    if data.shape[1] < 8:
        data = np.pad(data, ((0, 0), (0, 8 - data.shape[1])))
    return np.ascontiguousarray(data[:, :8]).view("<u8")[:, 0]


def _outside_range(values: np.ndarray, signal: Signal) -> np.ndarray | None:
    """Samples outside the DBC's [min|max], or None when none are (checked only when
    the raw bits can reach past the declared range at all)."""
    low = -np.inf if signal.minimum is None else float(signal.minimum)
    high = np.inf if signal.maximum is None else float(signal.maximum)
    if _in_word(signal):
        half = 1 << (signal.length - 1)
        raw_low, raw_high = (-half, half - 1) if signal.is_signed else (0, 2 * half - 1)
        ends = sorted((raw_low * signal.scale + signal.offset, raw_high * signal.scale + signal.offset))
        if ends[0] >= low - 1e-9 and ends[1] <= high + 1e-9:
            return None
    outside = (values < low) | (values > high)
    return outside if outside.any() else None


def _stale(counter: np.ndarray, time_s: np.ndarray, ok: np.ndarray, signal: Signal,
           period_s: float | None) -> np.ndarray:
    """Frames whose alive counter repeats the previous good frame's (a stale or repeated message),
    unless a whole turn of the counter's periods went by in between."""
    good = np.flatnonzero(ok)
    stale = np.zeros(ok.size, bool)
    if good.size < 2:
        return stale
    same = np.diff(counter[good]) == 0
    if period_s:
        same &= np.diff(time_s[good]) < 0.5 * (1 << signal.length) * period_s
    stale[good[1:][same]] = True
    return stale


def _lengths(dlc: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """Payload bytes of data frames; the FD table only when there are FD frames."""
    return payload_lengths(dlc, flags) if np.any(flags & FLAG_FD) else np.minimum(dlc, 8)


def _decode_message(bound: Bound, frames: FrameBatch, rows: np.ndarray, word: np.ndarray,
                    time_s: np.ndarray, series: dict[str, Series]) -> MessageQuality:
    """Check and decode every frame of one message: ``rows`` of ``frames``, ``word`` their payloads as u64.
    The contract's checksum rule is checked on the project's DBC only: another car's is its maker's."""
    message = bound.message
    quality = MessageQuality(message.name, message.frame_id, frames=int(time_s.size), length=message.length)
    lengths = _lengths(frames.dlc[rows], frames.flags[rows])
    ok = lengths == message.length
    quality.bad_dlc = int(time_s.size - np.count_nonzero(ok))
    if quality.bad_dlc:
        sizes, counts = np.unique(lengths[~ok], return_counts=True)
        quality.bad_lengths = {int(k): int(n) for k, n in zip(sizes, counts)}
    scratch = (np.empty_like(word), np.empty_like(word))
    signals = decodable(message)
    checksum = next((s for s in signals if s.name.endswith(CHECKSUM_SUFFIX) and bound.contract), None)
    if checksum is not None:
        good_sum = _checksum_ok(word, message.frame_id, checksum, scratch)
        quality.bad_checksum = int(np.count_nonzero(ok & ~good_sum))
        ok &= good_sum
    counter_signal = next((s for s in signals if s.name.endswith(COUNTER_SUFFIX) and s.multiplexer_signal is None),
                          None)
    period_s = message.cycle_time / 1000.0 if message.cycle_time else None
    if counter_signal is not None:
        stale = _stale(_raw(word, lambda: frames.data[rows], counter_signal), time_s, ok, counter_signal, period_s)
        quality.bad_counter = int(np.count_nonzero(stale))
        ok &= ~stale
    invalid_between: np.ndarray | int = 0
    if not ok.all():
        invalid_between = np.diff(np.cumsum(~ok)[ok])
        rows, word, time_s = rows[ok], word[ok], time_s[ok]
        scratch = (scratch[0][:word.size], scratch[1][:word.size])
    t = time_s
    payload = lambda: frames.data[rows]  # noqa: E731 - only for signals the u64 path cannot take
    quality.valid = int(t.size)
    counter = _raw(word, payload, counter_signal) if counter_signal is not None else None
    quality.lost, quality.gaps = _lost_and_gaps(t, counter, counter_signal.length if counter_signal else 0,
                                                period_s, invalid_between)
    pages = selected(message, lambda signal: _raw(word, payload, signal)) if t.size else {}
    for signal in signals:
        if signal not in (checksum, counter_signal):
            _add_series(series, quality, _Frames(message, t, word, payload, pages.get(signal.name)), signal,
                        scratch[0])
    return quality


@dataclass(frozen=True)
class _Frames:
    """The valid frames of one message: times, payloads as u64 and as a table, and the frames that
    carry one multiplexed signal (None: every frame)."""

    message: Message
    time_s: np.ndarray
    word: np.ndarray
    payload: Callable[[], np.ndarray]
    present: np.ndarray | None


def _add_series(series: dict[str, Series], quality: MessageQuality, frames: _Frames, signal: Signal,
                scratch: np.ndarray) -> None:
    """One signal's series: a sample per valid frame that carries it (a multiplexed signal only where its
    multiplexer selects it: the other frames' bits are another page's), outside its range NaN."""
    message, t = frames.message, frames.time_s
    values = _physical(frames.word, frames.payload, signal, scratch) if t.size else np.empty(0)
    if frames.present is not None:
        t, values = t[frames.present], values[frames.present]
    outside = _outside_range(values, signal)
    if outside is not None:  # e.g. an open thermocouple (raw 0x7FFF): no reading, not a temperature
        quality.out_of_range[signal.name] = int(np.count_nonzero(outside))
        values = np.where(outside, np.nan, values)
    # A name two messages share (a car's DBC: "CheckSum" in several) is the first's; the others MESSAGE.NAME.
    name = signal.name if signal.name not in series else f"{message.name}.{signal.name}"
    series[name] = Series(t, values, signal.unit or "", f"CAN {message.name}", _dbc_kind(signal))


def unwrap_counter(time_s: np.ndarray, raw: np.ndarray, modulus: int) -> np.ndarray:
    """A wrapping counter as a running total since the start of the recording.

    Within a stretch of frames the increments are taken modulo the range. Across a
    gap (key-off) the counter restarts from zero at key-on, so a value below the
    last one counts in full; a value above it continued through a recorder dropout.
    """
    raw = np.rint(raw).astype(np.int64)
    if raw.size == 0:
        return raw.astype(np.float64)
    step = np.diff(raw)
    increments = step & (modulus - 1) if modulus & (modulus - 1) == 0 else np.mod(step, modulus)
    restarted = np.flatnonzero((step < 0) & (np.diff(time_s) > GAP_S))
    increments[restarted] = raw[restarted + 1]
    return np.concatenate([[0], np.cumsum(increments)]).astype(np.float64)


def _ecu_kind(values: np.ndarray) -> str:
    finite = values[np.isfinite(values)]
    if finite.size and np.all(finite == np.rint(finite)) and finite.min() >= 0 and finite.max() <= 255:
        levels = np.flatnonzero(np.bincount(finite.astype(np.int64)))
        if levels.size <= 2 and np.all((levels == 0) | (levels == 1)):
            return "boolean"
        if levels.size <= 16:
            return "state"
    return "continuous"


def _ecu_series(signals: dict[str, SignalBatch], origin_ns: int, series: dict[str, Series],
                notes: list[str], messages: list[Message]) -> None:
    """Physical channels (XCP, or INCA/CANape measurement channels) by their contract names. A channel
    named as a DBC signal (a logger's decoded CAN) keeps that signal's range: an open thermocouple's
    3276.7 degC is no reading there either."""
    by_name = {s.name: s for m in messages for s in m.signals}
    for raster, batch in signals.items():
        if not len(batch):
            continue
        time_s = (batch.timestamp_ns - origin_ns).astype(np.float64) / 1e9
        for k, name in enumerate(batch.names):
            if name in series:
                notes.append(f"{name} is both a decoded CAN signal and a physical channel ({raster}): "
                             "used the CAN signal")
                continue
            values = np.asarray(batch.values[:, k], dtype=np.float64)
            if name in by_name:
                low, high = by_name[name].minimum, by_name[name].maximum
                outside = ((values < low) if low is not None else False) | ((values > high) if high is not None
                                                                          else False)
                if np.any(outside):
                    notes.append(f"{name} ({raster}): {int(np.count_nonzero(outside))} samples outside the DBC's "
                                 f"range [{'' if low is None else low}|{'' if high is None else high}]: "
                                 "no reading there")
                    values = np.where(outside, np.nan, values)
            unit = batch.units[k] if k < len(batch.units) else ""
            series[name] = Series(time_s, values, unit, f"ECU {raster}", _ecu_kind(values))


def _rows(databases: Databases, frames: FrameBatch, special: np.ndarray) -> list[tuple[Bound, np.ndarray]]:
    """Each bound message and the rows of its frames: its id, its id format, its bus channel."""
    ids, flags = frames.arbitration_id, frames.flags
    out = []
    for bound in databases.bound:
        message = bound.message
        rows = np.flatnonzero(ids == message.frame_id)
        if rows.size and (message.is_extended_frame or special[rows].any()):
            # Same id number, but an error or remote frame, or the other id format: not this message.
            kind = flags[rows] & (FLAG_ERROR | FLAG_REMOTE | FLAG_EXTENDED)
            rows = rows[kind == (FLAG_EXTENDED if message.is_extended_frame else 0)]
        on_channel = databases.on_channel(bound, frames.channel[rows]) if rows.size else None
        if on_channel is not None:
            rows = rows[on_channel]
        out.append((bound, rows))
    return out


def _unknown(frames: FrameBatch, claimed: list[np.ndarray]) -> dict[int, int]:
    """Frames of ids no message claimed (data frames only), by id."""
    flags = frames.flags
    known = np.zeros(len(frames), bool)
    known[np.concatenate(claimed) if claimed else np.empty(0, np.int64)] = True
    free = ~known & ((flags & (FLAG_ERROR | FLAG_REMOTE)) == 0)
    if not free.any():
        return {}
    unknown, counts = np.unique(frames.arbitration_id[free], return_counts=True)
    return {int(i): int(c) for i, c in zip(unknown, counts)}


def decode(frames: FrameBatch, signals: dict[str, SignalBatch], dbc: Databases | Database, origin_ns: int) -> Decoded:
    """Every DBC signal and physical channel of a run, checked, on seconds from ``origin_ns``."""
    databases = dbc if isinstance(dbc, Databases) else Databases.of(dbc)
    series: dict[str, Series] = {}
    notes: list[str] = []
    flags = frames.flags
    special = (flags & (FLAG_ERROR | FLAG_REMOTE | FLAG_EXTENDED)) != 0
    words = _words(frames.data)
    messages, claimed = [], []
    for bound, rows in _rows(databases, frames, special):
        if rows.size:
            claimed.append(rows)
            stamps = frames.timestamp_ns[rows]
            stamps -= origin_ns
            time_s = stamps.astype(np.float64)
            time_s /= 1e9
            messages.append(_decode_message(bound, frames, rows, words[rows], time_s, series))
        notes.extend(refusals(bound.message))
    error = (flags & FLAG_ERROR) != 0
    remote = ~error & ((flags & FLAG_REMOTE) != 0)
    unknown = _unknown(frames, claimed) if sum(r.size for r in claimed) + np.count_nonzero(error | remote) \
        < len(frames) else {}
    quality = FrameQuality(messages, unknown, int(np.count_nonzero(error)), int(np.count_nonzero(remote)))
    _ecu_series(signals, origin_ns, series, notes, databases.messages)
    counter = series.get(names.FUEL_COUNTER)
    if counter is not None:
        bits = next((s.length for m in databases.messages for s in m.signals if s.name == names.FUEL_COUNTER), 16)
        ok = np.isfinite(counter.values)
        series[names.FUEL_COUNTER_UL] = Series(
            counter.time_s[ok], unwrap_counter(counter.time_s[ok], counter.values[ok], 1 << bits), "uL",
            counter.source, "continuous")
    return Decoded(series, quality, tuple(notes))
