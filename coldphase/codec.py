"""Vectorized DBC signal packing and unpacking, on whole columns of frames at once.

cantools parses the DBC and owns the signal layout (start bit, length, byte order,
sign, scale, offset, float type); we only replace its per-frame ``decode_message``,
which runs at ~430k frames/s (field notes), with numpy over all frames of one id:
an hour of a busy bus is millions of frames and must decode in seconds. The values are
cantools' ``Message.decode`` ones (``benchmarks/bench_dbc.py`` checks it on public DBCs): a
multiplexed signal only in the frames its multiplexer chain selects, and a signal no frame of
its message can hold refused by name (``undecodable``), not by a traceback.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import cantools
import numpy as np
from cantools.database.can import Database, Message, Signal

from coldphase.errors import BadInputError, os_reason
from coldphase.shipped import VEHICLE_DBC

DEFAULT_DBC = VEHICLE_DBC


def load_dbc(path: str | Path | None = None, text: str | None = None) -> Database:
    """The DBC from a path or from text (as embedded in a run file), with one clear error if malformed."""
    try:
        # cantools types its loaders for diagnostics databases too; database_format="dbc" gives a CAN one
        if text is not None:
            return cast(Database, cantools.database.load_string(text, database_format="dbc", strict=False))
        path = Path(path) if path is not None else DEFAULT_DBC
        return cast(Database, cantools.database.load_file(str(path), database_format="dbc", strict=False))
    except FileNotFoundError as error:
        raise BadInputError(f"DBC not found: {error.filename}") from None
    except OSError as error:  # a folder, a file without read permission
        raise BadInputError(f"cannot read DBC {path}: {os_reason(error)}") from None
    except (cantools.database.UnsupportedDatabaseFormatError, ValueError, UnicodeDecodeError) as error:
        where = path if text is None else "embedded DBC"
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise BadInputError(f"malformed DBC {where}: {first_line}") from None


@dataclass(frozen=True)
class _Layout:
    """Where a signal's raw bits sit, as (first byte, bit shift, byte count, order)."""

    length: int
    big_endian: bool
    first_byte: int
    shift: int
    n_bytes: int

    @classmethod
    def of(cls, signal: Signal) -> "_Layout":
        length = signal.length
        if signal.byte_order == "little_endian":
            first_byte, shift = divmod(signal.start, 8)
            n_bytes = (shift + length + 7) // 8
            return cls(length, False, first_byte, shift, n_bytes)
        # Motorola: DBC start is the MSB in sawtooth numbering; the signal runs from bit
        # msb_bit of msb_byte down, then on through bit 7 of the following bytes.
        msb_byte, msb_bit = divmod(signal.start, 8)
        bits_after_first_byte = max(0, length - (msb_bit + 1))
        n_bytes = 1 + (bits_after_first_byte + 7) // 8
        shift = 8 * (n_bytes - 1) + msb_bit - (length - 1)
        return cls(length, True, msb_byte, shift, n_bytes)


def _gather(data: np.ndarray, layout: _Layout) -> np.ndarray:
    """The covering bytes of a signal as one uint64 per frame, least significant bit first."""
    word = np.zeros(data.shape[0], dtype=np.uint64)
    for k in range(layout.n_bytes):
        column = data[:, layout.first_byte + k].astype(np.uint64)
        if layout.big_endian:
            word |= column << np.uint64(8 * (layout.n_bytes - 1 - k))
        else:
            word |= column << np.uint64(8 * k)
    return word


def _gather_wide(data: np.ndarray, layout: _Layout) -> np.ndarray:
    """A signal over 9 bytes (a 64-bit one not on a byte boundary): 8 bytes in one word, the ninth
    shifted in, both already shifted down to the signal's lowest bit."""
    eight = _Layout(layout.length, layout.big_endian, layout.first_byte, layout.shift, 8)
    word = _gather(data, eight)
    ninth = data[:, layout.first_byte + 8].astype(np.uint64)
    if layout.big_endian:  # the ninth byte is the least significant: the word moves up over it
        return (word << np.uint64(8 - layout.shift)) | (ninth >> np.uint64(layout.shift))
    return (word >> np.uint64(layout.shift)) | (ninth << np.uint64(64 - layout.shift))


def extract_raw(data: np.ndarray, signal: Signal) -> np.ndarray:
    """Raw integer value of ``signal`` in every row of ``data`` (frames x bytes), sign applied
    (uint64 for an unsigned signal, int64 for a signed one, float64 for a float one)."""
    layout = _Layout.of(signal)
    if layout.n_bytes > 8:
        raw = _gather_wide(data, layout)
    else:
        raw = _gather(data, layout) >> np.uint64(layout.shift)
    if layout.length < 64:
        raw &= np.uint64((1 << layout.length) - 1)
    if signal.is_float:
        if layout.length == 32:
            return raw.astype(np.uint32).view(np.float32).astype(np.float64)
        return raw.view(np.float64)
    if signal.is_signed:
        return sign_extended(raw, layout.length)
    return raw


def sign_extended(raw: np.ndarray, length: int) -> np.ndarray:
    """Two's complement ``length``-bit raw values (uint64) as int64: the sign bit moved to bit 63 and
    shifted back arithmetically (no constant 1 << 63 to overflow, whatever the length)."""
    up = np.uint64(64 - length)
    return (raw << up).view(np.int64) >> np.int64(64 - length)


def decode_signal(data: np.ndarray, signal: Signal) -> np.ndarray:
    """Physical value of ``signal`` in every frame: raw * scale + offset, as float64."""
    raw = extract_raw(data, signal)
    return raw.astype(np.float64) * float(signal.scale) + float(signal.offset)


def signal_end(signal: Signal) -> int:
    """The payload bytes a frame needs for ``signal`` to lie in it (its last byte's index + 1)."""
    layout = _Layout.of(signal)
    return layout.first_byte + layout.n_bytes


def undecodable(message: Message) -> dict[int, str]:
    """Signals of ``message`` (by index in ``message.signals``) no frame of it can give, each with why.

    cantools (strict=False) loads DBCs whose signals do not fit their message; each such signal is
    refused in one line and left out, its message's other signals decoded as usual."""
    out: dict[int, str] = {}
    seen: set[str] = set()
    decoded: set[str] = set()  # the names whose signal is decoded: a multiplexer must be one of them
    for k, signal in enumerate(message.signals):
        why = _why_undecodable(signal, message, seen)
        seen.add(signal.name)
        if why is None:
            decoded.add(signal.name)
        else:
            out[k] = why
    grew = True
    while grew:  # a signal under a refused multiplexer is never selected, down the whole chain
        grew = False
        for k, signal in enumerate(message.signals):
            mux = signal.multiplexer_signal
            if k not in out and mux is not None and mux not in decoded:
                out[k], grew = f"its multiplexer {mux} is not decoded", True
                decoded.discard(signal.name)
    return out


def _why_undecodable(signal: Signal, message: Message, seen: set[str]) -> str | None:
    """Why no frame of ``message`` can give ``signal`` by itself (``seen``: the names before it), or None."""
    if signal.length < 1 or signal.length > 64:
        return f"{signal.length} bits (a signal has 1 to 64)"
    if signal.is_float and signal.length not in (32, 64):
        return f"a float of {signal.length} bits (IEEE 754 floats have 32 or 64)"
    if signal_end(signal) > message.length:
        return f"ends in byte {signal_end(signal)}, past the message's {message.length} bytes"
    if signal.name in seen:
        return "a second signal of that name in the message (cantools keeps the first)"
    return None


def refusals(message: Message) -> list[str]:
    """One line per signal of ``message`` no frame can give, naming it and why (``undecodable``)."""
    return [f"{message.name}.{message.signals[k].name}: not decoded: {why}"
            for k, why in undecodable(message).items()]


def decodable(message: Message) -> list[Signal]:
    """The signals of ``message`` that ``undecodable`` does not refuse."""
    refused = undecodable(message)
    return [s for k, s in enumerate(message.signals) if k not in refused]


def needed_bytes(message: Message) -> int:
    """Payload bytes a frame must have for every decodable signal of ``message`` to lie in it (the last one's end)."""
    return max((signal_end(s) for s in decodable(message)), default=0)


def selected(message: Message, raw_of: Callable[[Signal], np.ndarray]) -> dict[str, np.ndarray]:
    """Per multiplexed signal, the frames whose multiplexer chain selects it (SG_ m3, SG_MUL_VAL_ ranges):
    the multiplexer's raw value is one of the signal's ids, and the multiplexer is itself selected.
    Signals outside any multiplexer are in every frame and not listed. ``raw_of`` gives a signal's
    raw values in the frames (the caller's fastest way)."""
    out: dict[str, np.ndarray] = {}
    raws: dict[str, np.ndarray] = {}

    def mask(signal: Signal) -> np.ndarray | None:
        mux_name = signal.multiplexer_signal
        if mux_name is None:
            return None
        if signal.name not in out:
            if mux_name not in raws:
                raws[mux_name] = np.asarray(raw_of(message.get_signal_by_name(mux_name)), dtype=np.int64)
            here = np.isin(raws[mux_name], list(signal.multiplexer_ids or ()))
            parent = mask(message.get_signal_by_name(mux_name))
            out[signal.name] = here if parent is None else here & parent
        return out[signal.name]

    for signal in decodable(message):
        mask(signal)
    return out


def decode_message(data: np.ndarray, message: Message) -> dict[str, np.ndarray]:
    """The decodable signals of one message over a frames x bytes array of its payloads, NaN in the
    frames where a multiplexed signal's multiplexer does not select it (the value is not there: those
    bits belong to another page). The caller passes only frames that hold every decodable signal's bytes
    (``needed_bytes``): a missing byte is never taken as zero."""
    if data.shape[1] < needed_bytes(message):
        raise ValueError(f"{message.name}: {data.shape[1]} payload bytes, its signals need {needed_bytes(message)}")
    values = {signal.name: decode_signal(data, signal) for signal in decodable(message)}
    for name, present in selected(message, lambda signal: extract_raw(data, signal)).items():
        values[name][~present] = np.nan
    return values


def encode_message(message: Message, columns: dict[str, np.ndarray], n_frames: int) -> np.ndarray:
    """Payloads (n_frames x message.length, uint8) from physical columns; missing signals are zero.

    Values are rounded to the signal's resolution and clipped to its raw range, as an ECU does.
    """
    word = np.zeros(n_frames, dtype=np.uint64)
    if message.length > 8:
        raise ValueError(f"vectorized encoding handles classic 8-byte frames, not {message.name}")
    for signal in message.signals:
        if signal.name not in columns:
            continue
        if signal.byte_order != "little_endian" or signal.is_float:
            raise ValueError(f"vectorized encoding handles Intel integer signals, not {signal.name}")
        physical = np.asarray(columns[signal.name], dtype=np.float64)
        raw = np.round((physical - float(signal.offset)) / float(signal.scale))
        low, high = (-(1 << (signal.length - 1)), (1 << (signal.length - 1)) - 1) if signal.is_signed \
            else (0, (1 << signal.length) - 1)
        raw = np.clip(raw, low, high).astype(np.int64)
        mask = np.uint64((1 << signal.length) - 1)
        word |= (raw.astype(np.uint64) & mask) << np.uint64(signal.start)
    return word.view(np.uint8).reshape(n_frames, 8)[:, :message.length].copy()
