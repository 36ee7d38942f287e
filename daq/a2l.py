"""What the recorder needs from an A2L (ASAM MCD-2 MC 1.7), parsed by pya2ldb (``pya2l``), the
maintained open-source A2L parser (IF_DATA through the A2L's own A2ML).

From the module's ``IF_DATA XCP``: the event channels and the transport parameters
(XCP_ON_CAN ids, XCP_ON_UDP_IP / XCP_ON_TCP_IP address and port). Per name asked for:
the scalars it stands for (``daq/a2l_symbols.py``: MEASUREMENTs, array elements,
INSTANCE members) with address, extension, datatype, COMPU_METHOD (``daq/a2l_compu.py``),
unit and default events. The parse is cached on disk by the file's hash
(``daq/a2l_cache.py``): only the first start of a given A2L pays for it.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from coldphase.errors import BadInputError
from daq.a2l_cache import open_a2l, pya2l_session
from daq.a2l_symbols import DATATYPES, A2lMeasurement, resolve

__all__ = ["DATATYPES", "A2lDatabase", "A2lEvent", "A2lMeasurement", "XcpTransports", "load_a2l"]


@dataclass(frozen=True)
class A2lEvent:
    name: str
    short_name: str
    channel: int
    cycle_ns: int  # 0: not cyclic
    options: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)  # XCP 1.3+ tags, as read


@dataclass(frozen=True)
class XcpTransports:
    """IF_DATA XCP transport blocks; None where the A2L has none."""

    can_id_master: int | None = None
    can_id_slave: int | None = None
    can_bitrate: int | None = None
    udp: tuple[str, int] | None = None
    tcp: tuple[str, int] | None = None


@dataclass
class A2lDatabase:
    path: Path
    events: list[A2lEvent]
    transports: XcpTransports
    db: sqlite3.Connection = field(repr=False)  # pya2ldb's database, read-only
    cache_entry: Path | None = None
    partial: bool = False  # read from a cut-out of the file (daq/a2l_scan.py): only the recorded names
    _resolved: dict[str, list[A2lMeasurement]] = field(default_factory=dict, repr=False)

    @cached_property
    def names(self) -> frozenset[str]:
        """Every MEASUREMENT's name."""
        return frozenset(name for (name,) in self.db.execute("SELECT name FROM measurement"))

    @cached_property
    def session(self) -> Any:
        """pya2l's session on the same database (daq/a2l_cal.py reads CHARACTERISTICs through it)."""
        return pya2l_session(self.cache_entry / "a2l.a2ldb")

    def resolve(self, name: str) -> list[A2lMeasurement]:
        """The scalars ``name`` stands for: one for a scalar, every element of an array or structure."""
        if name not in self._resolved:
            self._resolved[name] = resolve(self.db, name, self.path.name)
        return self._resolved[name]

    def measurement(self, name: str) -> A2lMeasurement:
        """The one scalar ``name`` is; a whole array or structure is a BadInputError naming its first element."""
        found = self.resolve(name)
        if len(found) != 1:
            raise BadInputError(f"{name} in {self.path.name} is an array or structure of {len(found)} values "
                                f"({found[0].name}, ...): name one element")
        return found[0]

    def event(self, raster: str) -> A2lEvent:
        """An event channel by name, short name or number ("10ms", "0")."""
        for event in self.events:
            if raster in (event.name, event.short_name) or raster == str(event.channel):
                return event
        known = ", ".join(e.name for e in self.events) or "none"
        raise BadInputError(f"no XCP event {raster!r} in {self.path.name} (events: {known})")


def _events(xcp: dict[str, Any], origin: str) -> list[A2lEvent]:
    daq = xcp.get("DAQ") or []
    tagged = daq[-1] if daq and isinstance(daq[-1], dict) else {}
    raw_events = tagged.get("EVENT") or []
    if raw_events and not isinstance(raw_events[0], list):
        raw_events = [raw_events]
    return [_event(raw, origin) for raw in raw_events]


def _event(raw: list[Any], origin: str) -> A2lEvent:
    """One IF_DATA XCP EVENT: the standard's 8 positional fields, then (XCP 1.3/1.4) a taggedstruct
    of optional keywords (CONSISTENCY, MIN_CYCLE_TIME, CPU_LOAD, ...) that the recorder keeps but
    does not need; TIME_CYCLE 0 is an event without a fixed cycle."""
    fields = [value for value in raw if not isinstance(value, dict)]
    options = next((value for value in raw if isinstance(value, dict)), {})
    if len(fields) != 8 or "/end" in fields:  # pya2l hands a short block's "/end" on as a value
        given = fields.index("/end") if "/end" in fields else len(fields)
        raise BadInputError(f"{origin}: IF_DATA XCP EVENT {fields[0] if fields else ''!r} has {given} "
                            f"positional fields; the standard's 8 are NAME SHORT_NAME NUMBER DIRECTION "
                            f"MAX_DAQ_LIST TIME_CYCLE TIME_UNIT PRIORITY")
    name, short_name, channel, _direction, _max_daq, cycle, unit, _priority = fields
    try:
        channel, cycle, unit = int(channel), int(cycle), int(unit)
    except (TypeError, ValueError):
        raise BadInputError(f"{origin}: IF_DATA XCP EVENT {name!r}: NUMBER, TIME_CYCLE and TIME_UNIT must be "
                            f"integers, not {channel!r}, {cycle!r}, {unit!r}") from None
    if cycle and not 0 <= unit <= 9:
        raise BadInputError(f"{origin}: IF_DATA XCP EVENT {name!r}: TIME_UNIT {unit} is not 0 (1 ns) .. 9 (1 s)")
    return A2lEvent(str(name), str(short_name), channel, cycle * 10 ** unit if cycle else 0, dict(options))


def _eth(block: list[Any] | None) -> tuple[str, int] | None:
    if not block:
        return None
    port, where = block[1], block[2] if len(block) > 2 else {}  # block[0]: the protocol version
    host = where.get("ADDRESS") or where.get("HOST_NAME") or "localhost"
    return str(host), int(port)


def _transports(xcp: dict[str, Any]) -> XcpTransports:
    can_block = xcp.get("XCP_ON_CAN") or []
    can_tags = can_block[1] if len(can_block) > 1 and isinstance(can_block[1], dict) else {}
    return XcpTransports(
        can_id_master=can_tags.get("CAN_ID_MASTER"), can_id_slave=can_tags.get("CAN_ID_SLAVE"),
        can_bitrate=can_tags.get("BAUDRATE"), udp=_eth(xcp.get("XCP_ON_UDP_IP")), tcp=_eth(xcp.get("XCP_ON_TCP_IP")),
    )


_CACHE: dict[tuple[str, int, int], A2lDatabase] = {}  # (path, mtime, size): within one process


def load_a2l(path: str | Path, wanted: list[str] | None = None) -> A2lDatabase:
    """Read ``path`` (parsed once per file content, cached on disk); missing or malformed files are a
    BadInputError. ``wanted``: the names a recording needs, so that a first start of a large A2L may
    read only their blocks (``partial``: then the database holds little more than them)."""
    path = Path(path)
    try:
        status = path.stat()
    except OSError as error:
        raise BadInputError(f"cannot read A2L {path}: {error.strerror}") from error
    key = (str(path.resolve()), status.st_mtime_ns, status.st_size)
    if key in _CACHE:
        return _CACHE[key]
    db, xcp, entry, partial = open_a2l(path, wanted)
    database = database_of(path, db, xcp, entry, partial)
    if not partial:
        _CACHE[key] = database
    return database


def database_of(path: Path, db: sqlite3.Connection, xcp: dict[str, Any], entry: Path | None,
                partial: bool = False) -> A2lDatabase:
    """An A2lDatabase on pya2ldb's database ``db`` and the module's IF_DATA XCP."""
    return A2lDatabase(path, _events(xcp, path.name), _transports(xcp), db, entry, partial)
