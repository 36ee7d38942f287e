"""Which of a run's frames its CAN databases decode, and why the others are not exported.

An export writes what the frames hold and nothing else: a frame shorter than the bytes its
message's signals occupy (a Passat's 0x0D0 sent with 6 bytes where the DBC says 8) is not
decoded, since the missing bytes would have to be invented; it is counted and named in a
note. A log whose frames are none of the databases' messages is refused with how many frames
it holds and which ids, not with an empty file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coldphase.codec import needed_bytes, refusals
from coldphase.dbcs import Databases
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_REMOTE, FrameBatch

Key = tuple[int, int, bool, int]  # (bus channel, id, extended, payload bytes)
SHOWN_IDS = 5


def count_frames(batch: FrameBatch, counts: dict[Key, int], special: dict[str, int]) -> None:
    """Data frames (neither error nor remote) of ``batch`` added to ``counts`` by key, the others to ``special``."""
    error = (batch.flags & FLAG_ERROR) != 0
    remote = ~error & ((batch.flags & FLAG_REMOTE) != 0)
    special["error"] = special.get("error", 0) + int(np.count_nonzero(error))
    special["remote"] = special.get("remote", 0) + int(np.count_nonzero(remote))
    data = ~error & ~remote
    if not data.any():
        return
    lengths = batch.lengths()[data].astype(np.int64)
    keys = ((batch.channel[data].astype(np.int64) << 30 | batch.arbitration_id[data].astype(np.int64)) << 1
            | ((batch.flags[data] & FLAG_EXTENDED) != 0)) << 7 | lengths
    for key, n in zip(*np.unique(keys, return_counts=True)):
        key = int(key)
        pair = (key >> 38, (key >> 8) & 0x3FFFFFFF, bool(key >> 7 & 1), key & 0x7F)
        counts[pair] = counts.get(pair, 0) + int(n)


@dataclass
class Coverage:
    """Per bound message name the frames it decodes; what was left and why."""

    decoded: dict[str, int] = field(default_factory=dict)  # message name -> frames exported
    notes: list[str] = field(default_factory=list)
    unclaimed: dict[int, int] = field(default_factory=dict)  # id -> data frames of no message
    frames: int = 0  # data frames in the run
    special: dict[str, int] = field(default_factory=dict)  # "error", "remote" -> frames, never decoded


def coverage(databases: Databases, counts: dict[Key, int], special: dict[str, int]) -> Coverage:
    """What ``databases`` make of the frames counted in ``counts``."""
    out = Coverage(frames=sum(counts.values()), special=dict(special))
    claimed: set[Key] = set()
    by_id: dict[tuple[int, bool], list[Key]] = {}
    for key in counts:
        by_id.setdefault((key[1], key[2]), []).append(key)
    for bound in databases.bound:
        message = bound.message
        need = needed_bytes(message)
        mine = {k: counts[k] for k in by_id.get((message.frame_id, bool(message.is_extended_frame)), [])
                if databases.covers(bound, k[0])}
        claimed.update(mine)
        short = {k[3]: n for k, n in mine.items() if k[3] < need}
        if sum(mine.values()) - sum(short.values()):
            out.decoded[message.name] = sum(mine.values()) - sum(short.values())
            out.notes.extend(refusals(message))
        if short:
            sizes = ", ".join(f"{n} with {size} bytes" for size, n in sorted(short.items()))
            out.notes.append(f"0x{message.frame_id:X} {message.name}: {sizes}; its signals need {need} "
                             f"(the DBC says {message.length}): not exported, no byte is invented")
        other = {k[3]: n for k, n in mine.items() if need <= k[3] != message.length}
        if other:
            sizes = ", ".join(f"{n} with {size} bytes" for size, n in sorted(other.items()))
            out.notes.append(f"0x{message.frame_id:X} {message.name}: {sizes} where the DBC says {message.length}: "
                             f"exported, its signals lie in the first {need}")
    for key, n in counts.items():
        if key not in claimed:
            out.unclaimed[key[1]] = out.unclaimed.get(key[1], 0) + n
    return out


def nothing_decoded(path: object, databases: Databases, cover: Coverage) -> str:
    """Why a run gave no CAN sample: how many frames, which ids, which database."""
    if not cover.frames:
        others = " and ".join(f"{n} {kind}" for kind, n in cover.special.items() if n)
        return f"{path}: no CAN data frame to export ({others or 'no'} frames) and no ECU sample"
    ids = sorted(cover.unclaimed, key=lambda i: cover.unclaimed[i], reverse=True)
    shown = ", ".join(f"0x{i:X}" for i in ids[:SHOWN_IDS]) + (" ..." if len(ids) > SHOWN_IDS else "")
    if sum(cover.unclaimed.values()) == cover.frames:
        return (f"{path}: none of its {cover.frames} CAN frames ({len(ids)} ids: {shown}) is a message of "
                f"{databases.origin}: another vehicle's log? give its database with --dbc FILE")
    return (f"{path}: none of its {cover.frames} CAN frames decodes with {databases.origin}: "
            f"{'; '.join(cover.notes[:2])}" + (f"; {len(ids)} ids are none of its messages ({shown})" if ids else ""))
