"""One batch of raw CAN frames -> a block of physical values per DBC message, every frame kept.

An export shows the bus as recorded: one sample per frame of a message, including frames
the contract's checks find invalid (the run's quality record counts those; the analysis,
``postproc``, drops them), but only frames that hold every byte of the message's signals:
a shorter one is counted in a note (coverage.py), never decoded from zero-filled bytes.
Decoding is ``coldphase.codec``'s, vectorized over all frames of one id. A multiplexed signal is NaN
in the frames whose multiplexer does not select it (absent: empty in CSV, null in Parquet, NaN in
MF4, left out of a Foxglove message); a signal no frame can give (past its message's length) is
left out, named in a note (coverage.py). Values are rounded
to the decimals of the signal's resolution, so raw * 0.1 - 40 is written as 23.5, not
23.499999999999996: the same number, shorter in CSV and JSON.
"""

from __future__ import annotations

import numpy as np
from cantools.database.can import Signal

from coldphase.codec import decodable, decode_message, needed_bytes
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_REMOTE, FrameBatch
from daq.export.blocks import Block, RunInfo

MAX_DECIMALS = 9


def resolution_decimals(signal: Signal) -> int | None:
    """Decimals that write every value raw * scale + offset exactly, or None (a float signal, an odd scale)."""
    if signal.is_float:
        return None
    for decimals in range(MAX_DECIMALS + 1):
        factor = 10.0 ** decimals
        if all(abs(x * factor - round(x * factor)) < 1e-6 for x in (float(signal.scale), float(signal.offset))):
            return decimals
    return None


def _rounded(values: np.ndarray, signal: Signal) -> np.ndarray:
    """Values rounded to the signal's decimals where float64 holds those decimals at all: above 2**53 / 10**d
    (a 64-bit raw value) rounding would move the number (np.round scales it by 10**d first), so it is kept."""
    decimals = resolution_decimals(signal)
    if decimals is None:
        return values
    exact = np.abs(values) < 2.0 ** 53 / 10.0 ** decimals
    return np.round(values, decimals) if exact.all() else np.where(exact, np.round(values, decimals), values)


def decode_frames(frames: FrameBatch, info: RunInfo, wanted: set[str] | None) -> list[Block]:
    """A block per DBC message with frames in ``frames`` (only ``wanted`` signals when given)."""
    if not len(frames):
        return []
    kind = frames.flags & (FLAG_ERROR | FLAG_REMOTE | FLAG_EXTENDED)
    lengths = frames.lengths()
    blocks = []
    for bound in info.dbc.bound:
        message = bound.message
        signals = [s for s in decodable(message) if wanted is None or s.name in wanted]
        if not signals:
            continue
        wanted_kind = FLAG_EXTENDED if message.is_extended_frame else 0
        ours = (frames.arbitration_id == message.frame_id) & (kind == wanted_kind)
        ours &= lengths >= needed_bytes(message)  # a short frame's missing bytes are not invented (coverage.py)
        on_channel = info.dbc.on_channel(bound, frames.channel)
        rows = np.flatnonzero(ours if on_channel is None else ours & on_channel)
        if not rows.size:
            continue
        decoded = decode_message(frames.data[rows], message)
        values = np.column_stack([_rounded(decoded[s.name], s) for s in signals])
        blocks.append(Block("vehicle", message.name, [s.name for s in signals], [s.unit or "" for s in signals],
                            info.stretch(frames.timestamp_ns[rows]), values))
    return blocks
