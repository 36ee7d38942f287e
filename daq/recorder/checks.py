"""Record-time checks of every frame against the DBC and the vehicle contract, per batch with numpy.

What is checked (docs/contract.md), per message of the DBC:

- DLC: a data frame whose payload length differs from the DBC's is invalid;
- checksum: a signal named ``*_Checksum`` / ``*_CRC`` (8 bits, on a byte) must equal the
  sum of the message's other bytes plus the low byte of the frame id, modulo 256;
- alive counter: a signal named ``*_Counter`` / ``*_AliveCounter`` / ``*_Cnt`` must step by
  +1 modulo 2**bits per frame; a jump of k counts k - 1 frames lost. Invalid frames
  arrived, so they count as frames, but their counter is not read.
  After a silence of more than ``restart_s`` (an ECU powered down, a bus outage, which
  has its own event) counting starts afresh: a 4-bit counter cannot tell 17 lost frames from 1;
- ids that are not in the DBC are counted as unknown.

Invalid frames stay in the file as received (it is a recording); the counters go into
the run's quality record, and ``check`` returns the validity mask so whoever decodes
can use the very same rules instead of decoding a bad frame silently.
"""

from __future__ import annotations

import re
import threading
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np
from cantools.database.can import Database, Signal

from coldphase.codec import decodable, extract_raw
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_REMOTE, FrameBatch

CHECKSUM_NAME = re.compile(r"(^|_)(checksum|chksum|crc)$", re.IGNORECASE)
COUNTER_NAME = re.compile(r"(^|_)(alive_?)?(counter|cnt|ctr)$", re.IGNORECASE)
COUNTS = ("frames", "checksum_failures", "wrong_dlc", "counter_jumps", "frames_lost")


@dataclass(frozen=True)
class MessageRule:
    name: str
    length: int
    checksum_byte: int | None
    counter: Signal | None

    @property
    def counter_modulus(self) -> int:
        return 1 << self.counter.length if self.counter is not None else 0


def frame_key(channel: np.ndarray, arbitration_id: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """One int64 per frame naming its (channel, extended, id)."""
    return (channel.astype(np.int64) << 32) | (((flags & FLAG_EXTENDED) != 0).astype(np.int64) << 31) \
        | arbitration_id.astype(np.int64)


def key_label(key: int) -> str:
    """``0x0C0`` (standard), ``0x18FEF100`` (extended), ``@2`` appended for channel 2."""
    channel, extended, frame_id = key >> 32, (key >> 31) & 1, key & 0x1FFFFFFF
    label = f"0x{frame_id:08X}" if extended else f"0x{frame_id:03X}"
    return label if channel == 0 else f"{label}@{channel}"


def rules_from_dbc(db: Database | None) -> dict[int, MessageRule]:
    """The checks of every DBC message, keyed by frame id on channel 0 (``frame_key``)."""
    rules = {}
    for message in (db.messages if db is not None else []):
        # Only signals in every frame: one past the message's length has no bytes, a multiplexed one
        # counts only in its page's frames (its jumps across the others' would be false).
        signals = [s for s in decodable(message) if s.multiplexer_signal is None]
        checksum = next((s for s in signals if CHECKSUM_NAME.search(s.name)
                         and s.length == 8 and s.start % 8 == 0 and s.byte_order == "little_endian"), None)
        counter = next((s for s in signals if COUNTER_NAME.search(s.name) and s.length <= 8), None)
        key = (int(message.is_extended_frame) << 31) | message.frame_id
        rules[key] = MessageRule(message.name, message.length, checksum.start // 8 if checksum else None, counter)
    return rules


def contract_checksum(data: np.ndarray, frame_id: int, checksum_byte: int, length: int) -> np.ndarray:
    """(sum of the message's other bytes + low byte of the id) mod 256, per frame."""
    total = data[:, :length].astype(np.uint32).sum(axis=1) - data[:, checksum_byte]
    return ((total + (frame_id & 0xFF)) & 0xFF).astype(np.uint8)


class FrameChecker:
    """Applies the rules batch by batch, keeping running counts (thread-safe snapshots for the live view)."""

    def __init__(self, db: Database | None, restart_s: float = 1.0) -> None:
        self.rules = rules_from_dbc(db)
        self.restart_ns = int(restart_s * 1e9)
        self.counts: dict[int, dict[str, int]] = defaultdict(lambda: dict.fromkeys(COUNTS, 0))
        self.last_data: dict[int, np.ndarray] = {}
        self.error_frames: dict[int, int] = defaultdict(int)  # error class (the frame's id) -> frames
        self.remote_frames = 0
        self.total = 0
        self.version = 0  # bumps whenever a count changes
        self._last_counter: dict[int, tuple[int, int, int]] = {}  # key -> (counter, position, time_ns)
        self._lock = threading.Lock()

    def check(self, batch: FrameBatch) -> np.ndarray:
        """Validity of every frame of ``batch`` (error and remote frames count as valid)."""
        valid = np.ones(len(batch), bool)
        if not len(batch):
            return valid
        with self._lock:
            self.total += len(batch)
            self.version += 1
            special = (batch.flags & (FLAG_ERROR | FLAG_REMOTE)) != 0
            if special.any():
                self._count_special(batch.take(special))
            rows = np.flatnonzero(~special)
            keys = frame_key(batch.channel[rows], batch.arbitration_id[rows], batch.flags[rows])
            lengths = batch.lengths()
            for key in np.unique(keys).tolist():  # a bus has tens of ids: one compare per id is cheap
                mine = rows[keys == key]
                self.last_data[key] = batch.data[mine[-1]].copy()
                rule = self.rules.get(key & 0xFFFFFFFF)
                if rule is not None:
                    valid[mine] = self._check_message(key, rule, batch, lengths, mine)
                self.counts[key]["frames"] += len(mine)
        return valid

    def _count_special(self, special: FrameBatch) -> None:
        errors = (special.flags & FLAG_ERROR) != 0
        self.remote_frames += int((~errors).sum())
        classes, counts = np.unique(special.arbitration_id[errors], return_counts=True)
        for error_class, count in zip(classes.tolist(), counts.tolist()):
            self.error_frames[error_class] += count

    def _check_message(self, key: int, rule: MessageRule, batch: FrameBatch, lengths: np.ndarray,
                       rows: np.ndarray) -> np.ndarray:
        counts = self.counts[key]
        ok = lengths[rows] == rule.length
        counts["wrong_dlc"] += int((~ok).sum())
        data = batch.data[rows]
        if data.shape[1] < rule.length:
            data = np.pad(data, ((0, 0), (0, rule.length - data.shape[1])))
        if rule.checksum_byte is not None:
            expected = contract_checksum(data, key & 0x1FFFFFFF, rule.checksum_byte, rule.length)
            bad = ok & (data[:, rule.checksum_byte] != expected)
            counts["checksum_failures"] += int(bad.sum())
            ok &= ~bad
        if rule.counter is not None and ok.any():
            # Positions count every frame of the id, invalid ones too: they arrived, so they
            # are not lost, though their counter is not trusted.
            positions = counts["frames"] + np.flatnonzero(ok)
            self._check_counter(key, rule, extract_raw(data[ok], rule.counter).astype(np.int64), positions,
                                batch.timestamp_ns[rows][ok])
        return ok

    def _check_counter(self, key: int, rule: MessageRule, counter: np.ndarray, positions: np.ndarray,
                       stamps: np.ndarray) -> None:
        modulus = rule.counter_modulus
        previous = self._last_counter.get(key)
        if previous is None:
            previous = (-1, 0, np.iinfo(np.int64).min // 2)
        before = np.concatenate(([previous[0]], counter[:-1]))
        before_position = np.concatenate(([previous[1]], positions[:-1]))
        before_time = np.concatenate(([previous[2]], stamps[:-1]))
        counted = (counter - before) % modulus
        arrived = (positions - before_position) % modulus  # frames of this id since the previous good one
        follows = (before >= 0) & (stamps - before_time <= self.restart_ns)
        jumps = follows & (counted != arrived)
        self.counts[key]["counter_jumps"] += int(jumps.sum())
        self.counts[key]["frames_lost"] += int(((counted[jumps] - arrived[jumps]) % modulus).sum())
        self._last_counter[key] = (int(counter[-1]), int(positions[-1]), int(stamps[-1]))

    def quality(self) -> dict[str, Any]:
        """The running counts as the run file's quality record (docs/file-format.md)."""
        with self._lock:
            messages, unknown = {}, {}
            for key, counts in sorted(self.counts.items()):
                rule = self.rules.get(key & 0xFFFFFFFF)
                if rule is not None:
                    messages[key_label(key)] = {"name": rule.name, **counts}
                else:
                    unknown[key_label(key)] = counts["frames"]
            return {
                "frames": self.total,
                "messages": messages,
                "unknown_ids": unknown if self.rules else {},
                "unchecked_ids": {} if self.rules else unknown,  # no DBC: nothing to check against
                "error_frames": {f"0x{c:X}": n for c, n in sorted(self.error_frames.items())},
                "remote_frames": self.remote_frames,
            }

    def snapshot(self) -> tuple[dict[int, dict[str, int]], dict[int, np.ndarray], int]:
        """Copies of the per-id counts and last payloads, and the error frames, for another thread."""
        with self._lock:
            return ({k: dict(v) for k, v in self.counts.items()}, dict(self.last_data),
                    sum(self.error_frames.values()))
