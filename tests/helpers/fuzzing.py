"""Mutations of run files and a reader in a child process with a time limit: what the reader fuzz test
(tests/io/test_fuzz_readers.py) and benchmarks/fuzz_readers.py share.

A mutation is ``(kind, seed)``: the same file, kind and seed always give the same bytes, so a seed that
found a bug is kept as a regression test by its three values. Kinds: ``truncate`` (cut anywhere),
``flip`` (1-32 bit flips), ``link`` (a block link or record offset pointed elsewhere: into the file, past
its end, at zero, at itself) and ``count`` (a length, count or size field set huge). ``link`` and
``count`` know the block layout of each format: MDF 4 (``##XX`` blocks: length, link count, links), MDF 3
(two-letter blocks, 32-bit links), MCAP (opcode, 64-bit length records).

``ReaderChild`` reads files with ``coldphase.runfile.read_run`` in a separate process, one at a time, and
says for each: ``read`` (a RunData), ``refused`` (a one-line user error), ``bug`` (any other exception,
with where it was raised), ``crash`` (the process died: a segfault in a C extension) or ``hang`` (no
answer within the limit: the child is killed and a new one started).
"""

from __future__ import annotations

import json
import os
import random
import re
import select
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

KINDS = ("truncate", "flip", "link", "count")
HUGE = (0x7FFF_FFFF, 0xFFFF_FFFF, 0x7FFF_FFFF_FFFF_FFFF, 0xFFFF_FFFF_FFFF_FFFF, 1 << 40)
LIMIT_S = 10.0  # a read taking longer is a hang
START_LIMIT_S = 120.0  # the child's imports (asammdf, pandas: seconds on a loaded machine)
MEMORY_LIMIT = 3 << 30  # address space of the child: a huge count must fail, not take the machine
REPO = Path(__file__).resolve().parents[2]


# ---- block layouts ----------------------------------------------------------------------------

def _mdf4_blocks(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, link count, block length) of every ``##XX`` block header found."""
    blocks = []
    for match in re.finditer(rb"##[A-Z]{2}", data):
        at = match.start()
        if at % 8 or at + 24 > len(data):
            continue
        length, links = struct.unpack_from("<QQ", data, at + 8)
        if 24 <= length < len(data) and links < 4096 and at + 24 + 8 * links <= len(data):
            blocks.append((at, links, length))
    return blocks


def _mdf3_blocks(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, link fields, block size) of MDF 3 blocks: two letters, uint16 size, then 32-bit links."""
    fields = {b"HD": 3, b"DG": 4, b"CG": 3, b"CN": 5, b"CC": 0, b"TX": 0, b"PR": 0, b"CD": 1, b"CE": 0, b"TR": 1}
    blocks = []
    for match in re.finditer(rb"HD|DG|CG|CN|CC|TX|PR|CD|CE|TR", data):
        at = match.start()
        if at + 4 > len(data):
            continue
        size = struct.unpack_from("<H", data, at + 2)[0]
        links = fields[match.group()]
        if 4 + 4 * links <= size and at + size <= len(data):
            blocks.append((at, links, size))
    return blocks


def _mcap_records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, content length) of the top-level MCAP records, walked from the magic."""
    records, at = [], 8
    while at + 9 <= len(data):
        opcode, length = struct.unpack_from("<BQ", data, at)
        if at + 9 + length > len(data):
            break
        records.append((at, opcode, length))
        at += 9 + length
    return records


def _fields(data: bytes, suffix: str, rng: random.Random) -> tuple[int, int] | None:
    """A (position, width) of a link or offset field of some block, or None when none is found."""
    if suffix == ".mcap":
        records = [r for r in _mcap_records(data) if r[2] >= 8]
        if not records:
            return None
        at, _, length = rng.choice(records)
        return at + 9 + 8 * rng.randrange(max(1, min(length // 8, 8))), 8
    blocks = _mdf3_blocks(data) if data[:8] == b"MDF     " and data[8:12] < b"4" else _mdf4_blocks(data)
    blocks = [b for b in blocks if b[1]]
    if not blocks:
        return None
    at, links, _ = rng.choice(blocks)
    if data[at:at + 2] == b"##":
        return at + 24 + 8 * rng.randrange(links), 8
    return at + 4 + 4 * rng.randrange(links), 4


def _count_field(data: bytes, suffix: str, rng: random.Random) -> tuple[int, int] | None:
    """A length, count or size field: a record length (MCAP) or a field after a block's links (MDF)."""
    if suffix == ".mcap":
        records = _mcap_records(data)
        if not records:
            return None
        at, _, length = rng.choice(records)
        if length >= 8 and rng.random() < 0.5:  # inside the record: sizes, counts, offsets
            return at + 9 + 8 * rng.randrange(max(1, min(length // 8, 8))), 8
        return at + 1, 8
    if data[:8] == b"MDF     " and data[8:12] < b"4":
        blocks = _mdf3_blocks(data)
        if not blocks:
            return None
        at, links, size = rng.choice(blocks)
        start = at + 4 + 4 * links
        return (at + 2, 2) if size <= start - at + 4 else (start + 2 * rng.randrange((size - (start - at)) // 2 - 1), 4)
    blocks = _mdf4_blocks(data)
    if not blocks:
        return None
    at, links, length = rng.choice(blocks)
    start = at + 24 + 8 * links
    if length <= start - at + 8 or rng.random() < 0.2:
        return at + 8, 8  # the block length itself
    return start + 4 * rng.randrange((length - (start - at)) // 4 - 1), rng.choice((4, 8))


def mutate(data: bytes, suffix: str, kind: str, seed: int) -> bytes:
    """``data`` (a file of ``suffix``) damaged by one mutation of ``kind``, the same for the same seed."""
    rng = random.Random(f"{kind}:{seed}")
    if kind == "truncate":
        return data[:rng.randrange(len(data))]
    out = bytearray(data)
    if kind == "flip":
        for _ in range(rng.randint(1, 32)):
            out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
        return bytes(out)
    found = _fields(data, suffix, rng) if kind == "link" else _count_field(data, suffix, rng)
    if found is None:
        return mutate(data, suffix, "flip", seed)
    at, width = found
    if kind == "link":
        here = at
        value = rng.choice((rng.randrange(len(data)), rng.randrange(len(data)) & ~7, len(data) + rng.randrange(1 << 20),
                            0, here, rng.choice(HUGE)))
    else:
        value = rng.choice(HUGE)
    out[at:at + width] = (value & ((1 << (8 * width)) - 1)).to_bytes(width, "little")
    return bytes(out)


# What each reader is fuzzed on: the corpus files of its format (tests/helpers/foreign.py).
READERS = {"MCAP": (".mcap",), "MF4": (".mf4",), "MDF3": (".mdf",), "BLF": (".blf",), "ASC": (".asc",),
           "TRC": (".trc",), "candump": (".log",)}


def corpus_for(reader: str, files: list[Path]) -> list[Path]:
    return [f for f in files if f.suffix in READERS[reader]]


def plan(count: int, files: list[Path], start: int = 0) -> list[tuple[Path, str, int]]:
    """``count`` mutations spread evenly over the files and the kinds: (file, kind, seed)."""
    return [(files[i % len(files)], KINDS[(i // len(files)) % len(KINDS)], i) for i in range(start, start + count)]


# ---- the reader in a child process ------------------------------------------------------------

@dataclass(frozen=True)
class Outcome:
    status: str  # read, refused, bug, crash, hang
    detail: str = ""


class ReaderChild:
    """``tests/helpers/fuzz_child.py`` as a long-lived child: one file per request, ``LIMIT_S`` each."""

    def __init__(self, limit_s: float = LIMIT_S) -> None:
        self.limit_s = limit_s
        self.process: subprocess.Popen | None = None

    def _start(self) -> subprocess.Popen:
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        self.process = subprocess.Popen([sys.executable, "-m", "tests.helpers.fuzz_child", str(MEMORY_LIMIT)],
                                        cwd=REPO, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=subprocess.DEVNULL, bufsize=0)
        ready = self._answer(START_LIMIT_S)
        if ready.status != "ready":
            raise RuntimeError(f"the fuzz child did not start: {ready}")
        return self.process

    def read(self, path: Path) -> Outcome:
        if self.process is None or self.process.poll() is not None:
            self._start()
        self.process.stdin.write(f"{path}\n".encode())
        self.process.stdin.flush()
        return self._answer(self.limit_s)

    def _answer(self, limit_s: float) -> Outcome:
        """The child's next ``@@`` line, read from the raw pipe (a buffered reader could hold a line
        that ``select`` no longer sees)."""
        process, pending = self.process, b""
        while True:
            while b"\n" not in pending:
                ready, _, _ = select.select([process.stdout], [], [], limit_s)
                if not ready:
                    self.close()
                    return Outcome("hang", f"no answer within {limit_s:g} s")
                chunk = os.read(process.stdout.fileno(), 1 << 16)
                if not chunk:
                    code = process.wait()
                    self.process = None
                    return Outcome("crash", f"the reader's process died (exit {code})")
                pending += chunk
            line, pending = pending.split(b"\n", 1)
            if b"@@{" in line:  # a library's print without a newline may precede it
                answer = json.loads(line[line.index(b"@@{") + 2:])
                return Outcome(answer["status"], answer["detail"])

    def close(self) -> None:
        if self.process is not None:
            self.process.kill()
            self.process.wait()
            self.process = None

    def __enter__(self) -> "ReaderChild":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
