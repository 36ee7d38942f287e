"""What the recorder needs from an A2L, read with pya2ldb (``pya2l``), the maintained
open-source A2L parser (ASAP2 1.7, IF_DATA through the A2L's own A2ML).

For each MEASUREMENT: address, extension, datatype, conversion and unit; from the
module's ``IF_DATA XCP``: the event channels and the transport parameters
(XCP_ON_CAN ids, XCP_ON_UDP_IP / XCP_ON_TCP_IP address and port). An import costs
~1 s, so it happens once per recording.
"""

from __future__ import annotations

import contextlib
import io
import logging
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from coldphase.errors import BadInputError

# A2L datatype -> pyxcp DaqList type code and numpy dtype (little-endian; pyxcp swaps per the slave).
DATATYPES: dict[str, tuple[str, str]] = {
    "UBYTE": ("U8", "u1"), "SBYTE": ("I8", "i1"), "UWORD": ("U16", "<u2"), "SWORD": ("I16", "<i2"),
    "ULONG": ("U32", "<u4"), "SLONG": ("I32", "<i4"), "A_UINT64": ("U64", "<u8"), "A_INT64": ("I64", "<i8"),
    "FLOAT32_IEEE": ("F32", "<f4"), "FLOAT64_IEEE": ("F64", "<f8"),
}

# pya2l's IF_DATA parser drops repeated tagged values that are 0 (``if tmp_value:`` in
# aml/ifdata_parser.py), so "EVENT 0x0000" vanishes from DAQ_EVENT lists; these short
# lists are read from the raw IF_DATA text instead.
_DEFAULT_EVENTS = re.compile(r"/begin\s+DEFAULT_EVENT_LIST(.*?)/end", re.S)
_FIXED_EVENTS = re.compile(r"/begin\s+DAQ_EVENT\s+FIXED_EVENT_LIST(.*?)/end\s+DAQ_EVENT", re.S)
_EVENT_NUMBER = re.compile(r"EVENT\s+(0x[0-9A-Fa-f]+|\d+)")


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
class A2lMeasurement:
    name: str
    address: int
    extension: int
    datatype: str  # A2L datatype
    unit: str
    default_events: tuple[int, ...]
    bit_mask: int | None
    _compu: Any = field(repr=False)  # pya2l CompuMethod, evaluated on whole arrays

    @property
    def xcp_type(self) -> str:
        return DATATYPES[self.datatype][0]

    @property
    def size(self) -> int:
        return np.dtype(DATATYPES[self.datatype][1]).itemsize

    def to_physical(self, raw: np.ndarray) -> np.ndarray:
        """Raw ECU values -> physical, through the A2L's COMPU_METHOD (verbal tables keep the raw number)."""
        raw = np.asarray(raw)
        if self.bit_mask:
            mask = self.bit_mask
            raw = (raw.astype(np.int64) & mask) >> ((mask & -mask).bit_length() - 1)
        if self._compu.conversionType in ("TAB_VERB", "NO_COMPU_METHOD", "IDENTICAL"):
            return raw.astype(np.float64)
        return np.asarray(self._compu.int_to_physical(raw.astype(np.float64)), dtype=np.float64)


@dataclass
class A2lDatabase:
    path: Path
    text: str
    names: frozenset[str]  # every MEASUREMENT; details are looked up per name when asked for
    events: list[A2lEvent]
    transports: XcpTransports
    session: Any = field(repr=False, default=None)  # pya2l's in-memory database: keeps compu methods alive
    _resolved: dict[str, A2lMeasurement] = field(default_factory=dict, repr=False)

    def measurement(self, name: str) -> A2lMeasurement:
        """One MEASUREMENT (pya2l's inspect costs ~0.1 s each: only the requested ones are read)."""
        if name not in self._resolved:
            if name not in self.names:
                raise BadInputError(f"{name} is not a MEASUREMENT of {self.path.name}")
            self._resolved[name] = _measurement(self.session, name, self.path.name)
        return self._resolved[name]

    def event(self, raster: str) -> A2lEvent:
        """An event channel by name, short name or number ("10ms", "0")."""
        for event in self.events:
            if raster in (event.name, event.short_name) or raster == str(event.channel):
                return event
        known = ", ".join(e.name for e in self.events) or "none"
        raise BadInputError(f"no XCP event {raster!r} in {self.path.name} (events: {known})")


def _import_session(path: Path) -> Any:
    # pya2l installs rich's traceback hook on import and logs to stdout through rich:
    # keep the process's hook and the recorder's stdout ours.
    hook = sys.excepthook
    try:
        import pya2l
    finally:
        sys.excepthook = hook
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            session = pya2l.import_a2l(str(path), in_memory=True, progress_bar=False, loglevel="ERROR")
    except Exception as error:  # pya2l raises plain Exceptions for syntax errors
        raise BadInputError(f"{path}: not a readable A2L: {error}") from error
    _quiet_pya2l()
    return session


def _quiet_pya2l() -> None:
    """pya2l's IF_DATA parser logs (through rich, at ERROR) each optional tag it cannot read, e.g.
    a fractional float; what the recorder needs is checked here and named in one line instead."""
    for name in list(logging.root.manager.loggerDict):
        if name == "pya2l" or name.startswith("pya2l."):
            logging.getLogger(name).disabled = True


def _module_if_data(session: Any) -> dict[str, Any]:
    from pya2l import model

    module = session.query(model.Module).first()
    if module is None:
        raise BadInputError("the A2L has no MODULE")
    for parsed in session.parse_ifdata(module.if_data) or []:
        if isinstance(parsed, dict) and "XCP" in parsed:
            merged: dict[str, Any] = {}
            for block in parsed["XCP"]:
                merged.update(block)
            return merged
    return {}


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


def _default_events(raw_if_data: list[Any]) -> tuple[int, ...]:
    for section in raw_if_data or []:
        text = getattr(section, "raw", "") or ""
        match = _FIXED_EVENTS.search(text) or _DEFAULT_EVENTS.search(text)
        if match:
            return tuple(int(n, 0) for n in _EVENT_NUMBER.findall(match.group(1)))
    return ()


def _measurement(session: Any, name: str, origin: str) -> A2lMeasurement:
    from pya2l import model
    from pya2l.api import inspect

    m = inspect.Measurement(session, name)
    if m.datatype not in DATATYPES:
        raise BadInputError(f"{name} in {origin}: datatype {m.datatype} cannot be recorded")
    if m.ecuAddress is None:
        raise BadInputError(f"{name} in {origin} has no ECU_ADDRESS")
    if m.arraySize or any(d for d in (m.matrixDim.x, m.matrixDim.y, m.matrixDim.z) if d and d > 1):
        raise BadInputError(f"{name} in {origin} is an array: only scalar measurements are recorded")
    row = session.query(model.Measurement).filter_by(name=name).first()
    unit = m.physUnit or getattr(m.compuMethod, "unit", None) or ""
    return A2lMeasurement(m.name, int(m.ecuAddress), int(m.ecuAddressExtension or 0), m.datatype, unit,
                          _default_events(row.if_data), m.bitMask, m.compuMethod)


_CACHE: dict[tuple[str, int, int], A2lDatabase] = {}  # (path, mtime, size): a re-import costs ~1 s


def load_a2l(path: str | Path) -> A2lDatabase:
    """Parse ``path`` (once per file version per process); missing or malformed files are a BadInputError."""
    path = Path(path)
    try:
        text = path.read_text(encoding="latin-1")
        status = path.stat()
    except OSError as error:
        raise BadInputError(f"cannot read A2L {path}: {error.strerror}") from error
    key = (str(path.resolve()), status.st_mtime_ns, status.st_size)
    if key in _CACHE:
        return _CACHE[key]
    if "/begin PROJECT" not in text:
        raise BadInputError(f"{path}: not an A2L file (no /begin PROJECT)")
    session = _import_session(path)
    xcp = _module_if_data(session)
    from pya2l import model

    names = frozenset(name for (name,) in session.query(model.Measurement.name))
    _CACHE[key] = A2lDatabase(path, text, names, _events(xcp, path.name), _transports(xcp), session)
    return _CACHE[key]
