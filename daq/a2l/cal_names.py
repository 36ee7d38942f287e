"""Calibration parameter names -> ``A2lCharacteristic``: a CHARACTERISTIC by its name, or an INSTANCE
of a TYPEDEF_STRUCTURE walked by accessors down to a TYPEDEF_CHARACTERISTIC (``params.counter_max``,
``params.axes[1].low``). An A2L name may itself contain dots (XCPlite names its CHARACTERISTICs
``params.counter_max``), so an exact CHARACTERISTIC wins, then the longest prefix that is an INSTANCE.

Plain SQL on pya2ldb's database, as ``daq/a2l/symbols.py`` does for measurements; pya2l's own
``inspect`` has no view of an INSTANCE's members as characteristics.
"""

from __future__ import annotations

import itertools
import re
import sqlite3
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l.cal import KINDS, A2lCharacteristic, FormConversion
from daq.a2l.symbols import DATATYPES
from daq.a2l.segments import declared_segments, segment_of

_ACCESSOR = re.compile(r"\[(\d+)\]|\.([A-Za-z_]\w*)")
_CHARACTERISTIC = ('SELECT name, "longIdentifier", type, deposit, conversion, "lowerLimit", "upperLimit", '
                   "matrix_dim_id, number_id, phys_unit_id, rid, address, ecu_address_extension_id, read_only "
                   "FROM characteristic WHERE name = ?")
_TYPEDEF = ('SELECT name, "longIdentifier", type, deposit, conversion, "lowerLimit", "upperLimit", '
            "matrix_dim_id, number_id, phys_unit_id, rid FROM typedef_characteristic WHERE name = ?")


@dataclass(frozen=True)
class _Node:
    name: str
    address: int
    typedef: str
    dims: tuple[int, ...] = ()


def _value(db: sqlite3.Connection, query: str, key: Any) -> Any:
    if key is None:
        return None
    row = db.execute(query, (key,)).fetchone()
    return row[0] if row else None


def resolve_parameter(a2l: Any, name: str) -> A2lCharacteristic:
    db, origin = a2l.db, a2l.path.name
    row = db.execute(_CHARACTERISTIC, (name,)).fetchone()
    if row is not None:
        extension = int(_value(db, "SELECT extension FROM ecu_address_extension WHERE rid = ?", row[12]) or 0)
        placed = _Placed(int(row[11]), extension, bool(row[13]), "axis_descr._characteristic_rid")
        return _build(a2l, name, row[:11], placed)
    cuts = [i for i, char in enumerate(name) if char in ".[" and i > 0]
    for prefix in [name] + [name[:i] for i in reversed(cuts)]:
        found = db.execute('SELECT "typedefName", address, ecu_address_extension_id, matrix_dim_id FROM instance '
                           "WHERE name = ?", (prefix,)).fetchone()
        if found is not None:
            node = _Node(prefix, int(found[1]), found[0], _dims(db, found[3]))
            extension = int(_value(db, "SELECT extension FROM ecu_address_extension WHERE rid = ?", found[2]) or 0)
            return _leaf(a2l, _walk(db, node, name[len(prefix):], origin), extension)
    known = parameter_names(a2l)
    listed = ", ".join(known[:12]) + (f", ... ({len(known)} in all)" if len(known) > 12 else "") if known else "none"
    raise BadInputError(f"{name} is not a CHARACTERISTIC (or an INSTANCE member) of {origin} (it has: {listed})")


def _walk(db: sqlite3.Connection, node: _Node, rest: str, origin: str) -> _Node:
    accessors = _ACCESSOR.findall(rest)
    if "".join(f"[{i}]" if i else f".{m}" for i, m in accessors) != rest:
        raise BadInputError(f"{node.name}{rest}: cannot read {rest!r} as [index] and .member accessors")
    for index, member in accessors:
        if index:
            if not node.dims or int(index) >= node.dims[0]:
                raise BadInputError(f"{node.name}[{index}] in {origin}: "
                                    + (f"the array has {node.dims[0]} elements" if node.dims else "not an array"))
            step = _size(db, node.typedef) * int(np.prod(node.dims[1:]))
            node = _Node(f"{node.name}[{index}]", node.address + int(index) * step, node.typedef, node.dims[1:])
            continue
        if node.dims:
            raise BadInputError(f"{node.name} in {origin} is an array of {node.dims[0]}: "
                                f"give an index before .{member}")
        members = {m.name.rsplit(".", 1)[-1]: m for m in _members(db, node)}
        if member not in members:
            raise BadInputError(f"{node.name} in {origin} has no member {member} "
                                f"(members: {', '.join(members) or 'none: it is not a structure'})")
        node = members[member]
    return node


def _members(db: sqlite3.Connection, node: _Node) -> list[_Node]:
    rid = _value(db, "SELECT rid FROM typedef_structure WHERE name = ?", node.typedef)
    rows = db.execute('SELECT name, "typedefName", "addressOffset", matrix_dim_id FROM structure_component '
                      "WHERE _typedef_structure_rid = ? ORDER BY rid", (rid,)) if rid is not None else []
    return [_Node(f"{node.name}.{m}", node.address + int(offset), typedef, _dims(db, matrix))
            for m, typedef, offset, matrix in rows]


def _size(db: sqlite3.Connection, typedef: str) -> int:
    size = _value(db, "SELECT size FROM typedef_structure WHERE name = ?", typedef)
    if size is not None:
        return int(size)
    row = db.execute(_TYPEDEF, (typedef,)).fetchone()
    if row is None:
        raise BadInputError(f"typedef {typedef} is not a TYPEDEF_STRUCTURE or TYPEDEF_CHARACTERISTIC")
    datatype = _datatype(db, row[3], typedef)
    return int(np.prod(_shape(db, row, "axis_descr._typedef_characteristic_rid")[0] or (1,))) * \
        np.dtype(DATATYPES[datatype][1]).itemsize


def _leaf(a2l: Any, node: _Node, extension: int) -> A2lCharacteristic:
    row = a2l.db.execute(_TYPEDEF, (node.typedef,)).fetchone()
    if row is None or node.dims:
        what = f"an array of {node.dims[0]}" if node.dims else "a structure, or not a TYPEDEF_CHARACTERISTIC"
        raise BadInputError(f"{node.name} in {a2l.path.name} is {what}: name one parameter, e.g. "
                            f"{(parameter_leaves(a2l.db, node) or [node.name])[0]}")
    placed = _Placed(node.address, extension, False, "axis_descr._typedef_characteristic_rid")
    return _build(a2l, node.name, row, placed)


def _dims(db: sqlite3.Connection, matrix_id: int | None) -> tuple[int, ...]:
    if matrix_id is None:
        return ()
    numbers = db.execute("SELECT numbers FROM matrix_dim_numbers WHERE rm_rid = ? ORDER BY position", (matrix_id,))
    return tuple(int(n) for (n,) in numbers if n > 1)


def _datatype(db: sqlite3.Connection, deposit: str, name: str) -> str:
    row = db.execute('SELECT datatype FROM fnc_values JOIN record_layout ON record_layout.rid = '
                     "fnc_values._record_layout_rid WHERE record_layout.name = ?", (deposit,)).fetchone()
    if row is None or row[0] not in DATATYPES:
        raise BadInputError(f"{name}: RECORD_LAYOUT {deposit} has no FNC_VALUES of a supported type "
                            f"({row[0] if row else 'none'})")
    return row[0]


def _axis(db: sqlite3.Connection, rid: int, attribute: str, name: str) -> np.ndarray:
    """A fixed axis's points (FIX_AXIS_PAR_DIST, FIX_AXIS_PAR, FIX_AXIS_PAR_LIST), as the A2L gives them."""
    if attribute != "FIX_AXIS":
        raise BadInputError(f"{name} has a {attribute}: only CURVEs and MAPs on fixed axes (FIX_AXIS) are supported")
    row = db.execute('SELECT "offset", distance, numberapo FROM fix_axis_par_dist WHERE _axis_descr_rid = ?',
                     (rid,)).fetchone()
    if row is not None:
        return row[0] + row[1] * np.arange(row[2], dtype=np.float64)
    row = db.execute('SELECT "offset", shift, numberapo FROM fix_axis_par WHERE _axis_descr_rid = ?', (rid,)).fetchone()
    if row is not None:
        return row[0] + 2.0 ** row[1] * np.arange(row[2], dtype=np.float64)
    listed = db.execute('SELECT v."axisPts_Value" FROM fix_axis_par_list_value v JOIN fix_axis_par_list l ON '
                        "v.faplv_rid = l.rid WHERE l._axis_descr_rid = ? ORDER BY v.position", (rid,)).fetchall()
    if listed:
        return np.array([r[0] for r in listed], dtype=np.float64)
    raise BadInputError(f"{name}: its FIX_AXIS has no FIX_AXIS_PAR, FIX_AXIS_PAR_DIST or FIX_AXIS_PAR_LIST")


def _shape(db: sqlite3.Connection, row: tuple, owner: str) -> tuple[tuple[int, ...], tuple[np.ndarray, ...]]:
    """(MATRIX_DIM or axis points in A2L order, the axes) of a CHARACTERISTIC or TYPEDEF_CHARACTERISTIC row."""
    name, kind, matrix_id, number_id, rid = row[0], row[2], row[7], row[8], row[10]
    if kind == "VALUE":
        return (), ()
    if kind == "VAL_BLK":
        dims = _dims(db, matrix_id) or tuple(n for n in [_value(db, "SELECT number FROM number WHERE rid = ?",
                                                                 number_id)] if n and n > 1)
        return dims or (1,), ()
    table, column = owner.split(".")
    axes = tuple(_axis(db, axis_rid, attribute, name) for axis_rid, attribute in db.execute(
        f"SELECT rid, attribute FROM {table} WHERE {column} = ? ORDER BY rid", (rid,)))  # noqa: S608 (fixed names)
    return tuple(len(a) for a in axes), axes


@dataclass(frozen=True)
class _Placed:
    """Where a parameter's values sit (a CHARACTERISTIC's own address, or an INSTANCE member's) and which
    table holds its axes."""

    address: int
    extension: int
    read_only: bool
    owner: str  # "table.column" of its AXIS_DESCRs


def _build(a2l: Any, name: str, row: tuple, placed: _Placed) -> A2lCharacteristic:
    db, origin = a2l.db, a2l.path.name
    address, owner = placed.address, placed.owner
    _, description, kind, deposit, conversion, lower, upper, _, _, unit_id, _ = row
    if kind not in KINDS:
        raise BadInputError(f"{name} in {origin} is a {kind}: only {', '.join(KINDS)} are supported")
    datatype = _datatype(db, deposit, f"{name} in {origin}")
    dims, axes = _shape(db, row, owner)
    compu = _conversion(a2l, conversion)
    unit = _value(db, "SELECT unit FROM phys_unit WHERE rid = ?", unit_id) or compu.unit or ""
    layout = _value(db, 'SELECT fnc_values."indexMode" FROM fnc_values JOIN record_layout ON record_layout.rid = '
                        "fnc_values._record_layout_rid WHERE record_layout.name = ?", deposit)
    shape = tuple(reversed(dims)) if kind != "VALUE" else ()
    c = A2lCharacteristic(name, kind, address, placed.extension, datatype, shape, float(lower), float(upper), str(unit),
                          placed.read_only, compu, description or "", dims, layout == "COLUMN_DIR", axes)
    c.big_endian = _big_endian(db, owner, row[10], f"{name} in {origin}")
    c.segment = segment_of(declared_segments(a2l), address, c.size)
    return c


_BYTE_ORDERS = {"MSB_LAST": False, "MSB_FIRST": True}


def _big_endian(db: sqlite3.Connection, owner: str, rid: int, name: str) -> bool:
    """The parameter's BYTE_ORDER, else MOD_COMMON's, else Intel (MSB_LAST); the deprecated BIG_ENDIAN and
    LITTLE_ENDIAN, whose meaning the standard itself warns about, are refused in one line."""
    table = "characteristic" if owner.endswith("._characteristic_rid") else "typedef_characteristic"
    own = f'SELECT b."byteOrder" FROM {table} t JOIN byte_order b ON b.rid = t.byte_order_id WHERE t.rid = ?'
    module = db.execute('SELECT b."byteOrder" FROM mod_common m JOIN byte_order b ON b.rid = m.byte_order_id '
                        "ORDER BY m.rid").fetchone()
    order = _value(db, own, rid) or (module[0] if module else None)  # noqa: S608 (fixed table names)
    if order is None:
        return False
    if order not in _BYTE_ORDERS:
        raise BadInputError(f"{name}: BYTE_ORDER {order} is ambiguous (deprecated): give MSB_FIRST or MSB_LAST")
    return _BYTE_ORDERS[order]


def _conversion(a2l: Any, name: str) -> Any:
    """The COMPU_METHOD from the cached database; a FORM through pya2l (``daq/a2l/cal.py`` says why)."""
    if _value(a2l.db, 'SELECT "conversionType" FROM compu_method WHERE name = ?', name) != "FORM":
        return a2l.conversion(name)
    from pya2l.api.inspect import CompuMethod

    compu = CompuMethod.get(a2l.session, name)  # None where pya2l cannot build it (it logs why)
    if compu is None:
        lacking = a2l.db.execute("SELECT 1 FROM mod_par").fetchone() is None
        raise BadInputError(f"{a2l.path.name}: COMPU_METHOD {name} (FORM) cannot be read by pya2l"
                            + (" (a FORM needs the module's MOD_PAR, which the A2L lacks)" if lacking else ""))
    return FormConversion(name, compu)


def parameter_leaves(db: sqlite3.Connection, node: _Node) -> list[str]:
    """Every TYPEDEF_CHARACTERISTIC under ``node`` by its dotted name: arrays of structures expanded."""
    characteristic = db.execute("SELECT 1 FROM typedef_characteristic WHERE name = ?", (node.typedef,)).fetchone()
    if not characteristic and not db.execute("SELECT 1 FROM typedef_structure WHERE name = ?",
                                             (node.typedef,)).fetchone():
        return []  # a TYPEDEF_MEASUREMENT, AXIS or BLOB: nothing to calibrate
    if node.dims:
        return [leaf for index in itertools.product(*(range(d) for d in node.dims))
                for leaf in parameter_leaves(db, _element(db, node, index))]
    if characteristic:
        return [node.name]
    return [leaf for member in _members(db, node) for leaf in parameter_leaves(db, member)]


def _element(db: sqlite3.Connection, node: _Node, index: tuple[int, ...]) -> _Node:
    size, address = _size(db, node.typedef), node.address
    for axis, i in enumerate(index):
        address += i * size * int(np.prod(node.dims[axis + 1:]))
    return _Node(node.name + "".join(f"[{i}]" for i in index), address, node.typedef)


def parameter_names(a2l: Any) -> list[str]:
    """CHARACTERISTICs in file order, then every INSTANCE's TYPEDEF_CHARACTERISTIC members."""
    db = a2l.db
    names = [name for (name,) in db.execute("SELECT name FROM characteristic ORDER BY rid")]
    for name, typedef, address, matrix in db.execute('SELECT name, "typedefName", address, matrix_dim_id '
                                                     "FROM instance ORDER BY rid").fetchall():
        names += parameter_leaves(db, _Node(name, int(address), typedef, _dims(db, matrix)))
    return names


def supported_parameters(a2l: Any) -> list[A2lCharacteristic]:
    """Every parameter that can be calibrated; the others are named on stderr, one line each."""
    out = []
    for name in parameter_names(a2l):
        try:
            out.append(resolve_parameter(a2l, name))
        except BadInputError as error:
            print(f"skipped {error}", file=sys.stderr)
    return out


def characteristic(a2l: Any, name: str) -> A2lCharacteristic:
    """One parameter by name; unknown names and kinds that cannot be calibrated are one line."""
    return resolve_parameter(a2l, name)


def characteristic_names(a2l: Any) -> list[str]:
    """Every calibration parameter of the A2L."""
    return parameter_names(a2l)
