"""Vector's binary logging format (CANalyzer, CANoe, python-can's BLFWriter).

Frames through python-can's ``can.BLFReader`` (coldphase/runfile/canlog.py). Beside it this module
walks the file's objects itself, because python-can's reader says nothing of what it skips: a
container cut part way loses its last objects quietly (the header's object count says how many
the file should hold), the error frames of the object types it does not parse (CAN_ERROR,
CAN_FD_ERROR_64) are dropped, so are CAN messages outside any container, and a file of only LIN,
Ethernet or driver objects reads as empty.
The object layout is python-can's own (its ``can.io.blf`` structs), the types Vector's binlog's.
"""

from __future__ import annotations

import zlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from coldphase.runfile.base import Recovered, RunData
from coldphase.runfile.canlog import ByHand, not_recoverable, read_log

KIND = "BLF"
CONTAINER = 10
RESTORE_POINT = 115  # binlog's restore points: not in the header's object count
CAN_FRAMES = {1, 73, 86, 100, 101}  # CAN_MESSAGE(2), CAN_ERROR_EXT, CAN_FD_MESSAGE(_64): python-can reads these
ERROR_FRAMES = {2, 104}  # CAN_ERROR, CAN_FD_ERROR_64: python-can drops these
LOOSE_FRAMES = {1, 86}  # CAN_MESSAGE(2) outside a log container (an old or converted file): python-can skips them
# What a file without CAN frames holds, by object type as Vector's binlog numbers them (the ObjectType
# enum of Vector's binlog headers): each bus by its family, 55 and 56 J1708, not LIN, where they sit among LIN's.
_FAMILIES = {
    "LIN": (*range(11, 22), 42, 43, 54, *range(57, 65), 75, 87, 88, 89, 105), "J1708": (55, 56),
    "MOST": (*range(22, 26), *range(32, 40), *range(67, 71), *range(76, 86), 95),
    "FlexRay": (29, 30, 40, 41, 45, *range(47, 51), 66), "Ethernet": (71, 102, 103, 114, *range(120, 124)),
    "environment variable": (6, 7, 8, 9), "AFDX": (97, 98, 106, 107, 109), "ARINC 429": (110, 111, 112, 113),
    "WLAN": (93, 94), "data lost": (125, 126),
}
NAMES = {1: "CAN message", 86: "CAN message", 100: "CAN FD message", 101: "CAN FD message", 73: "error",
         2: "error", 104: "error", 3: "overload", 4: "CAN statistics", 31: "driver error", 74: "driver error",
         44: "hardware sync", 65: "text", 72: "system variable", 92: "comment", 96: "marker", 5: "trigger",
         46: "GPS", 51: "realtime clock", 90: "serial", 91: "driver overrun", 99: "K-Line", 118: "test structure",
         119: "diagnostic request", 124: "function bus", 127: "watermark", 128: "trigger condition",
         129: "CAN setting change", **{t: name for name, types in _FAMILIES.items() for t in types}}


def read(path: Path) -> RunData:
    import can  # python-can's io package loads only for a log

    return read_log(path, KIND, can.BLFReader, _by_hand)


@dataclass
class _Walk:
    """The file's objects as its own headers give them."""

    valid: bool = False  # the file header is a BLF's
    count: int = 0  # objects the file header counts
    declared_size: int = 0
    file_size: int = 0
    start_s: float = 0.0
    kinds: Counter = field(default_factory=Counter)  # object type -> whole objects found
    outside: Counter = field(default_factory=Counter)  # outside any log container (python-can reads none)
    errors: list[Any] = field(default_factory=list)  # can.Message of the error objects
    loose: list[Any] = field(default_factory=list)  # can.Message of CAN messages outside any container
    stop: str = ""  # why the walk ended before the end of the file


def _by_hand(path: Path) -> ByHand:
    walk = _walk(path)
    hand = ByHand(messages=walk.errors + walk.loose)
    found = sum(n for kind, n in walk.kinds.items() if kind != RESTORE_POINT)
    size = path.stat().st_size
    cut = []
    if 0 < size < walk.declared_size:
        cut.append(f"{size} of the {walk.declared_size} bytes its header declares")
    if found < walk.count:
        cut.append(f"{found} of the {walk.count} objects its header counts, {walk.count - found} lost"
                   f"{': ' + walk.stop if walk.stop else ''}")
    hand.cut = "; ".join(cut) or None
    if walk.errors:
        hand.notes.append(f"{len(walk.errors)} error frames read from the BLF's CAN_ERROR and CAN_FD_ERROR_64 "
                          "objects, which python-can's reader drops")
    if walk.loose:
        hand.notes.append(f"{len(walk.loose)} CAN frames outside any log container, which python-can's reader "
                          "skips, read")
    if walk.valid and not sum(walk.kinds[t] - walk.outside[t] for t in CAN_FRAMES) + len(hand.messages):
        hand.holds = _holds(walk, found)
    return hand


def _holds(walk: _Walk, found: int) -> str:
    """What a BLF without a CAN frame holds: "a BLF with 3 objects, none a CAN frame: 2 LIN, 1 text"."""
    names: Counter = Counter()
    for kind, n in walk.kinds.items():
        if kind != RESTORE_POINT:
            names[NAMES.get(kind, f"type {kind}")] += n
    what = ", ".join(f"{n} {name}" for name, n in names.most_common())
    if not found:
        return f"an empty BLF: no object in it{'; ' + walk.stop if walk.stop else ''}"
    outside = sum(walk.outside.values())
    where = f" ({outside} outside any log container, where python-can reads none)" if outside else ""
    stop = f"; {walk.stop}" if walk.stop and found < walk.count else ""
    none = "none a CAN frame in a log container" if outside else "none a CAN frame"
    return f"a BLF with {found} object{'s' * (found != 1)}, {none}{': ' + what if what else ''}{where}{stop}"


def _walk(path: Path) -> _Walk:
    from can.io.blf import FILE_HEADER_STRUCT, LOG_CONTAINER_STRUCT, OBJ_HEADER_BASE_STRUCT, systemtime_to_timestamp

    walk, inner = _Walk(file_size=path.stat().st_size), b""
    with open(path, "rb") as file:
        head = file.read(FILE_HEADER_STRUCT.size)
        if len(head) < FILE_HEADER_STRUCT.size or head[:4] != b"LOGG":
            return walk
        header = FILE_HEADER_STRUCT.unpack(head)
        walk.valid = True
        walk.declared_size, walk.count = header[10], header[12]
        walk.start_s = systemtime_to_timestamp(header[14:22])
        file.seek(header[1])
        while (obj := _next_object(file, OBJ_HEADER_BASE_STRUCT.size, walk)) is not None:
            kind, body = obj
            if kind != CONTAINER:
                walk.outside[kind] += 1
                walk.kinds[kind] += 1
                if kind in ERROR_FRAMES:
                    _error(walk, kind, body)
                elif kind in LOOSE_FRAMES and (message := _loose_frame(body, walk.start_s)) is not None:
                    walk.loose.append(message)
                continue
            if len(body) < OBJ_HEADER_BASE_STRUCT.size + LOG_CONTAINER_STRUCT.size:
                walk.stop = f"the last container is cut ({len(body)} bytes of it)"
                break
            method = LOG_CONTAINER_STRUCT.unpack_from(body, OBJ_HEADER_BASE_STRUCT.size)[0]
            data = body[OBJ_HEADER_BASE_STRUCT.size + LOG_CONTAINER_STRUCT.size:]
            try:
                inner += zlib.decompressobj().decompress(data) if method == 2 else data
            except zlib.error:
                walk.stop = "a compressed container is damaged"
                break
            inner = _inner_objects(inner, walk)
            if walk.stop:
                break
    if inner.strip(b"\0") and not walk.stop:
        walk.stop = f"the last object is cut ({len(inner)} bytes of it)"
    return walk


def _next_object(file: BinaryIO, base: int, walk: _Walk) -> tuple[int, bytes] | None:
    """The next top-level object (type, its bytes from its signature on), or None at the end."""
    head = file.read(base)
    if len(head) < base:
        return None
    size, kind = int.from_bytes(head[8:12], "little"), int.from_bytes(head[12:16], "little")
    if head[:4] != b"LOBJ" or size < base:
        walk.stop = "an object's header is damaged"
        return None
    body = head + file.read(min(size - base, walk.file_size - file.tell()))  # a damaged size asks for GBs
    if len(body) < size:
        if kind != CONTAINER:
            walk.stop = f"the last object is cut ({len(body)} of its {size} bytes)"
            return None
        walk.stop = f"the last container is cut ({len(body)} of its {size} bytes)"
    file.read(size % 4)  # padding, as python-can's reader skips it
    return kind, body


def _inner_objects(data: bytes, walk: _Walk) -> bytes:
    """Count the whole objects of the containers' stream; what is left continues in the next container."""
    from can.io.blf import OBJ_HEADER_BASE_STRUCT

    unpack, pos, end, kinds = OBJ_HEADER_BASE_STRUCT.unpack_from, 0, len(data), walk.kinds
    while True:
        start = data.find(b"LOBJ", pos, pos + 8)  # objects are padded to 4 or 8 bytes
        if start < 0 and end - pos >= 8:
            walk.stop = "an object inside a container is damaged"  # where python-can's reader fails too
            return b""
        if start < 0 or start + 16 > end:
            return data[pos:]
        _, _, _, size, kind = unpack(data, start)
        if size < 16 or start + size > end:
            return data[start:]
        kinds[kind] += 1
        if kind in ERROR_FRAMES:
            _error(walk, kind, data[start:start + size])
        pos = start + size


def _error(walk: _Walk, kind: int, body: bytes) -> None:
    message = _error_frame(kind, body, walk.start_s)
    if message is not None:
        walk.errors.append(message)


def _stamp(body: bytes, start_s: float, size: int) -> tuple[float, int] | None:
    """An object's time (its header's, on the file's start) and where its own fields begin, or None
    when it is shorter than its header and ``size`` bytes of fields."""
    from can.io.blf import OBJ_HEADER_V1_STRUCT, OBJ_HEADER_V2_STRUCT

    header = OBJ_HEADER_V1_STRUCT if int.from_bytes(body[6:8], "little") == 1 else OBJ_HEADER_V2_STRUCT
    pos = 16 + header.size
    if len(body) < pos + size:
        return None
    flags, _, _, stamp = header.unpack_from(body, 16)
    return stamp * (1e-5 if flags == 1 else 1e-9) + start_s, pos


def _error_frame(kind: int, body: bytes, start_s: float) -> Any:
    """A CAN_ERROR (channel only) or CAN_FD_ERROR_64 (channel and the frame's id) as an error frame.
    Their payload is Vector's error description, not SocketCAN's layout that an error frame's
    payload means here: counted and timed, not decoded."""
    import can

    found = _stamp(body, start_s, 16 if kind == 104 else 2)
    if found is None:
        return None
    seconds, pos = found
    if kind == 2:
        channel, can_id = int.from_bytes(body[pos:pos + 2], "little"), 0
    else:
        channel, can_id = body[pos], int.from_bytes(body[pos + 12:pos + 16], "little")
    return can.Message(timestamp=seconds, arbitration_id=can_id & 0x1FFFFFFF, is_extended_id=bool(can_id >> 31),
                       is_error_frame=True, channel=channel - 1, dlc=0)


def _loose_frame(body: bytes, start_s: float) -> Any:
    """A CAN_MESSAGE(2) outside any container, its fields as python-can reads them inside one."""
    import can
    from can.io.blf import CAN_MSG_STRUCT

    found = _stamp(body, start_s, CAN_MSG_STRUCT.size)
    if found is None:
        return None
    seconds, pos = found
    channel, flags, dlc, can_id, data = CAN_MSG_STRUCT.unpack_from(body, pos)
    return can.Message(timestamp=seconds, arbitration_id=can_id & 0x1FFFFFFF, is_extended_id=bool(can_id >> 31),
                       is_remote_frame=bool(flags & 0x80), is_rx=not flags & 1, dlc=dlc, data=data[:dlc],
                       channel=channel - 1)


def recover(path: Path, out: Path | None) -> Recovered:
    return not_recoverable(path, KIND)
