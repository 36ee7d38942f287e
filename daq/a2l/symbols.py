"""Names a user measures -> scalar ECU variables (address, type, conversion), per ASAM MCD-2 MC 1.7.

A name is a MEASUREMENT, an INSTANCE or a CHARACTERISTIC with a DAQ event, then accessors: ``Curve[2]``, ``Map[1][0]``,
``params.delay_us``, ``axes[1].pos.x``. INSTANCEs point at a TYPEDEF_STRUCTURE (its
STRUCTURE_COMPONENTs at their offsets, nested) or a TYPEDEF_MEASUREMENT. A name that
ends on an array or a structure stands for all its elements (``Curve`` = ``Curve[0]``
.. ``Curve[3]``). MATRIX_DIM (or the older ARRAY_SIZE) gives the dimensions; elements
are laid out as LAYOUT says, ROW_DIR (the default: the last index runs fastest, as in C)
or COLUMN_DIR. An A2L name may itself contain dots or brackets, so the longest prefix
that is a MEASUREMENT or INSTANCE wins.

Lookups are plain SQL on pya2ldb's database (see ``daq/a2l/cache.py``), one variable at
a time: a 50,000-measurement A2L costs nothing until a name is asked for.
"""

from __future__ import annotations

import itertools
import re
import sqlite3
from dataclasses import dataclass
from math import prod
from typing import NamedTuple

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l.compu import Conversion, read_conversion

# A2L datatype -> pyxcp DaqList type code and numpy dtype (little-endian; pyxcp swaps per the slave).
DATATYPES: dict[str, tuple[str, str]] = {
    "UBYTE": ("U8", "u1"), "SBYTE": ("I8", "i1"), "UWORD": ("U16", "<u2"), "SWORD": ("I16", "<i2"),
    "ULONG": ("U32", "<u4"), "SLONG": ("I32", "<i4"), "A_UINT64": ("U64", "<u8"), "A_INT64": ("I64", "<i8"),
    "FLOAT32_IEEE": ("F32", "<f4"), "FLOAT64_IEEE": ("F64", "<f8"),
}
MAX_ELEMENTS = 4096  # one name may stand for this many variables (a whole array or structure)
MAX_DEPTH = 32  # structures nested in structures: deeper is a TYPEDEF_STRUCTURE that contains itself

# pya2l's IF_DATA parser drops repeated tagged values that are 0 (``if tmp_value:`` in
# aml/ifdata_parser.py), so "EVENT 0x0000" vanishes from DAQ_EVENT lists; these short
# lists are read from the raw IF_DATA text instead.
_DEFAULT_EVENTS = re.compile(r"/begin\s+DEFAULT_EVENT_LIST(.*?)/end", re.S)
_FIXED_EVENTS = re.compile(r"/begin\s+DAQ_EVENT\s+FIXED_EVENT_LIST(.*?)/end\s+DAQ_EVENT", re.S)
_EVENT_NUMBER = re.compile(r"EVENT\s+(0x[0-9A-Fa-f]+|\d+)")
_ACCESSOR = re.compile(r"\[(\d+)\]|\.([A-Za-z_][\w]*)")


@dataclass(frozen=True)
class A2lMeasurement:
    """One scalar the ECU can sample: a MEASUREMENT, or one element or member of one."""

    name: str
    address: int
    extension: int
    datatype: str  # A2L datatype
    unit: str
    default_events: tuple[int, ...]
    bit_mask: int | None
    conversion: Conversion

    @property
    def xcp_type(self) -> str:
        return DATATYPES[self.datatype][0]

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(DATATYPES[self.datatype][1])

    @property
    def size(self) -> int:
        return self.dtype.itemsize

    @property
    def integer(self) -> bool:
        """An integer whose physical value is its raw one (no scaling): stored in its own type."""
        return self.dtype.kind in "iu" and self.conversion.kind in ("IDENTICAL", "TAB_VERB")

    def to_integer(self, raw: np.ndarray) -> np.ndarray:
        """Raw values of an ``integer`` measurement in its own dtype, through BIT_MASK; exact at 64 bits."""
        raw = np.asarray(raw, dtype=self.dtype.newbyteorder("="))
        if not self.bit_mask:
            return raw
        mask = self.bit_mask & ((1 << (8 * self.size)) - 1)
        unsigned = raw.view(raw.dtype.str.replace("i", "u"))
        return ((unsigned & unsigned.dtype.type(mask)) >> unsigned.dtype.type((mask & -mask).bit_length() - 1)
                ).astype(raw.dtype)

    def to_physical(self, raw: np.ndarray) -> np.ndarray:
        """Raw ECU values -> physical, through BIT_MASK (masked, shifted down) and the COMPU_METHOD."""
        raw = np.asarray(raw)
        if self.bit_mask:
            mask = self.bit_mask
            raw = (raw.astype(np.int64) & mask) >> ((mask & -mask).bit_length() - 1)
        return self.conversion.to_physical(raw)


@dataclass(frozen=True)
class _Type:
    """What sits at an address: a scalar (datatype set) or a TYPEDEF_STRUCTURE (struct_rid set)."""

    size: int
    datatype: str = ""
    conversion: str = "NO_COMPU_METHOD"
    bit_mask: int | None = None
    unit: str = ""
    struct_rid: int | None = None


@dataclass(frozen=True)
class _Node:
    name: str
    address: int
    type: _Type
    dims: tuple[int, ...] = ()
    strides: tuple[int, ...] = ()  # bytes per step of each index


def _array(name: str, address: int, type_: _Type, dims: tuple[int, ...], column_major: bool) -> _Node:
    """ROW_DIR: the last index runs fastest (C); COLUMN_DIR: the first one does."""
    strides, step = [0] * len(dims), type_.size
    for axis in (range(len(dims)) if column_major else reversed(range(len(dims)))):
        strides[axis], step = step, step * dims[axis]
    return _Node(name, address, type_, dims, tuple(strides))


@dataclass(frozen=True)
class _Root:
    extension: int
    events: tuple[int, ...]
    origin: str


def resolve(db: sqlite3.Connection, name: str, origin: str) -> list[A2lMeasurement]:
    """Every scalar ``name`` stands for, in memory order; a BadInputError names what is wrong."""
    for prefix in _prefixes(name):
        found = (_measurement_node(db, prefix, origin) or _instance_node(db, prefix, origin)
                 or _characteristic_node(db, prefix, origin))
        if found is not None:
            node, root = found
            return [_leaf(db, leaf, root) for leaf in _walk(db, node, name[len(prefix):], root)]
    raise BadInputError(f"{name} is not a MEASUREMENT, an INSTANCE member or a measurable CHARACTERISTIC of {origin}")


def _prefixes(name: str) -> list[str]:
    cuts = [i for i, char in enumerate(name) if char in ".[" and i > 0]
    return [name] + [name[:i] for i in reversed(cuts)]


def _walk(db: sqlite3.Connection, node: _Node, rest: str, root: _Root) -> list[_Node]:
    accessors = _ACCESSOR.findall(rest)
    if "".join(f"[{i}]" if i else f".{m}" for i, m in accessors) != rest:
        raise BadInputError(f"{node.name}{rest}: cannot read {rest!r} as [index] and .member accessors")
    nodes = [node]
    for index, member in accessors:
        nodes = [_step(db, n, int(index) if index else None, member, root) for n in nodes]
    leaves = [leaf for n in nodes for leaf in _expand(db, n, root)]
    return leaves


def _step(db: sqlite3.Connection, node: _Node, index: int | None, member: str, root: _Root) -> _Node:
    if index is not None:
        if not node.dims:
            raise BadInputError(f"{node.name} in {root.origin} is not an array: [{index}] does not apply")
        if index >= node.dims[0]:
            raise BadInputError(f"{node.name}[{index}] in {root.origin}: the array has {node.dims[0]} elements")
        return _Node(f"{node.name}[{index}]", node.address + index * node.strides[0], node.type, node.dims[1:],
                     node.strides[1:])
    if node.dims:
        raise BadInputError(f"{node.name} in {root.origin} is an array of {node.dims[0]}: "
                            f"give an index before .{member}")
    if node.type.struct_rid is None:
        raise BadInputError(f"{node.name} in {root.origin} is not a structure: it has no member {member}")
    row = db.execute('SELECT "typedefName", "addressOffset", matrix_dim_id, layout_id, address_type_id FROM '
                     "structure_component WHERE _typedef_structure_rid = ? AND name = ?",
                     (node.type.struct_rid, member)).fetchone()
    if row is None:
        members = [m for (m,) in db.execute("SELECT name FROM structure_component WHERE _typedef_structure_rid = ?",
                                            (node.type.struct_rid,))]
        raise BadInputError(f"{node.name} in {root.origin} has no member {member} (members: {', '.join(members)})")
    return _component(db, node, member, row, root)


def _component(db: sqlite3.Connection, parent: _Node, member: str, row: tuple, root: _Root) -> _Node:
    typedef, offset, matrix_id, layout_id, pointer = row
    if pointer is not None:  # 1.7.1: the member holds an address, what it points to lies elsewhere
        raise BadInputError(f"{parent.name}.{member} in {root.origin} has an ADDRESS_TYPE (a pointer): only direct "
                            "addresses are measured")
    if parent.name.count(".") >= MAX_DEPTH:
        raise BadInputError(f"{parent.name} in {root.origin}: structures nested deeper than {MAX_DEPTH} (a "
                            "TYPEDEF_STRUCTURE that contains itself?)")
    return _array(f"{parent.name}.{member}", parent.address + int(offset), _typedef(db, typedef, root.origin),
                  _dims(db, matrix_id), _column_major(db, layout_id))


def _expand(db: sqlite3.Connection, node: _Node, root: _Root) -> list[_Node]:
    """A node down to its scalars: all array elements, then all structure members."""
    if node.dims:
        count = prod(node.dims)
        if count > MAX_ELEMENTS:
            raise BadInputError(f"{node.name} in {root.origin} has {count} elements; measure a part, e.g. "
                                f"{node.name}[0]")
        elements = []
        for indices in itertools.product(*(range(d) for d in node.dims)):
            address = node.address + sum(i * s for i, s in zip(indices, node.strides))
            elements += _expand(db, _Node(node.name + "".join(f"[{i}]" for i in indices), address, node.type), root)
        return sorted(elements, key=lambda n: n.address)  # memory order (COLUMN_DIR differs from index order)
    if node.type.struct_rid is None:
        return [node]
    # a pointer member (ADDRESS_TYPE) is left out of its structure's scalars: it is measured by no name
    members = db.execute('SELECT name, "typedefName", "addressOffset", matrix_dim_id, layout_id, address_type_id FROM '
                         "structure_component WHERE _typedef_structure_rid = ? AND address_type_id IS NULL "
                         "ORDER BY rid", (node.type.struct_rid,))
    leaves = [leaf for name, *row in list(members) for leaf in _expand(db, _component(db, node, name, tuple(row), root),
                                                                     root)]
    if len(leaves) > MAX_ELEMENTS:
        raise BadInputError(f"{node.name} in {root.origin} has {len(leaves)} scalar members; measure a part")
    return leaves


def _leaf(db: sqlite3.Connection, node: _Node, root: _Root) -> A2lMeasurement:
    t = node.type
    if not 0 <= node.address + t.size <= 1 << 32:  # an ODT entry holds 32 address bits (and the extension)
        raise BadInputError(f"{node.name} in {root.origin}: address 0x{node.address:X} does not fit XCP's 32 bits")
    conversion = read_conversion(db, t.conversion, f"{node.name} in {root.origin}")
    return A2lMeasurement(node.name, node.address, root.extension, t.datatype, t.unit or conversion.unit,
                          root.events, t.bit_mask, conversion)


class _ScalarRow(NamedTuple):
    """A MEASUREMENT's or TYPEDEF_MEASUREMENT's columns that make its type (the same in both tables)."""

    datatype: str
    conversion: str
    mask_id: int | None
    unit_id: int | None
    bit_operation_id: int | None = None
    byte_order_id: int | None = None


def _scalar(db: sqlite3.Connection, name: str, row: _ScalarRow, origin: str) -> _Type:
    datatype, conversion, mask_id, unit_id, bit_operation, byte_order_id = row
    _check_byte_order(db, name, byte_order_id, origin)
    if bit_operation is not None:  # shifts and a sign extension that would otherwise be left out silently
        raise BadInputError(f"{name} in {origin} has a BIT_OPERATION (shift, sign extension), which is not applied "
                            "here: it is not measured")
    if datatype not in DATATYPES:
        raise BadInputError(f"{name} in {origin}: datatype {datatype} cannot be recorded "
                            f"(recordable: {', '.join(DATATYPES)})")
    mask = _value(db, "SELECT mask FROM bit_mask WHERE rid = ?", mask_id)
    unit = _value(db, "SELECT unit FROM phys_unit WHERE rid = ?", unit_id) or ""
    return _Type(np.dtype(DATATYPES[datatype][1]).itemsize, datatype, conversion, mask, unit)


def module_byte_order(db: sqlite3.Connection) -> str | None:
    """MOD_COMMON's BYTE_ORDER (the ECU's), where the A2L gives one: what measurements and parameters without
    their own are stored in."""
    row = db.execute('SELECT b."byteOrder" FROM mod_common m JOIN byte_order b ON b.rid = m.byte_order_id '
                     "ORDER BY m.rid").fetchone()
    return row[0] if row else None


def _check_byte_order(db: sqlite3.Connection, name: str, byte_order_id: int | None, origin: str) -> None:
    """pyxcp decodes DAQ in the slave's byte order, which the A2L's MOD_COMMON BYTE_ORDER (MSB_LAST when
    it gives none) describes: a variable of its own other BYTE_ORDER would be read byte-swapped, so it is refused."""
    own = _value(db, 'SELECT "byteOrder" FROM byte_order WHERE rid = ?', byte_order_id)
    if own is None:
        return
    module = module_byte_order(db) or "MSB_LAST"
    if own != module:
        raise BadInputError(f"{name} in {origin} has BYTE_ORDER {own}, the ECU (MOD_COMMON) {module}: DAQ is "
                            "decoded in the ECU's byte order, so it is not measured")


def _measurement_node(db: sqlite3.Connection, name: str, origin: str) -> tuple[_Node, _Root] | None:
    row = db.execute("SELECT rid, datatype, conversion, bit_mask_id, phys_unit_id, ecu_address_extension_id, "
                     "matrix_dim_id, layout_id, _if_data_association_id, address_type_id, bit_operation_id, "
                     "byte_order_id FROM measurement WHERE name = ?", (name,)).fetchone()
    if row is None:
        return None
    rid, datatype, conversion, mask_id, unit_id, ext_id, matrix_id, layout_id, if_data_id, pointer, *bits = row
    if pointer is not None:
        raise BadInputError(f"{name} in {origin} has an ADDRESS_TYPE (a pointer): only direct addresses are measured")
    address = _value(db, "SELECT address FROM ecu_address WHERE _measurement_rid = ?", rid)
    if address is None:
        raise BadInputError(f"{name} in {origin} has no ECU_ADDRESS")
    dims = _dims(db, matrix_id) or tuple(n for n in [_value(db, "SELECT number FROM array_size WHERE "
                                                            "_measurement_rid = ?", rid)] if n and n > 1)
    scalar = _scalar(db, name, _ScalarRow(datatype, conversion, mask_id, unit_id, *bits), origin)
    node = _array(name, int(address), scalar, dims, _column_major(db, layout_id))
    return node, _Root(_extension(db, ext_id), default_events(db, if_data_id), origin)


def _characteristic_node(db: sqlite3.Connection, name: str, origin: str) -> tuple[_Node, _Root] | None:
    """A VALUE or VAL_BLK CHARACTERISTIC that names a DAQ event in its IF_DATA XCP: XCPlite writes the
    arrays it measures (``A2lCreateMeasurementArray``/``Matrix``) so, and CANape samples them. A VAL_BLK's
    MATRIX_DIM x y is indexed ``[y][x]``, x fastest for ROW_DIR (as ``daq/a2l/cal.py`` reads it)."""
    row = db.execute('SELECT type, address, deposit, conversion, phys_unit_id, ecu_address_extension_id, '
                     "matrix_dim_id, number_id, _if_data_association_id, bit_mask_id, byte_order_id "
                     "FROM characteristic WHERE name = ?",
                     (name,)).fetchone()
    if row is None:
        return None
    kind, address, deposit, conversion, unit_id, ext_id, matrix_id, number_id, if_data_id, mask_id, order_id = row
    events = default_events(db, if_data_id)
    if kind not in ("VALUE", "VAL_BLK") or not events:
        raise BadInputError(f"{name} in {origin} is a {kind} CHARACTERISTIC without a DAQ event: calibrate it "
                            "with daq calibrate (only a VALUE or VAL_BLK with IF_DATA XCP DAQ_EVENT is measured)")
    layout = db.execute('SELECT f.datatype, f."indexMode" FROM record_layout r JOIN fnc_values f ON '
                        "f._record_layout_rid = r.rid WHERE r.name = ?", (deposit,)).fetchone()
    if layout is None:
        raise BadInputError(f"{name} in {origin}: RECORD_LAYOUT {deposit} has no FNC_VALUES")
    scalar = _scalar(db, name, _ScalarRow(layout[0], conversion, mask_id, unit_id, None, order_id), origin)
    dims = _dims(db, matrix_id) or tuple(n for n in [_value(db, "SELECT number FROM number WHERE rid = ?",
                                                            number_id)] if n and n > 1)
    # [y][x] indexing with x fastest is C order over the reversed MATRIX_DIM (COLUMN_DIR: y fastest)
    node = _array(name, int(address), scalar, tuple(reversed(dims)), layout[1] == "COLUMN_DIR")
    return node, _Root(_extension(db, ext_id), events, origin)


def _instance_node(db: sqlite3.Connection, name: str, origin: str) -> tuple[_Node, _Root] | None:
    row = db.execute('SELECT "typedefName", address, ecu_address_extension_id, matrix_dim_id, layout_id, '
                     "_if_data_association_id, address_type_id FROM instance WHERE name = ?", (name,)).fetchone()
    if row is None:
        return None
    typedef, address, ext_id, matrix_id, layout_id, if_data_id, pointer = row
    if pointer is not None:
        raise BadInputError(f"{name} in {origin} has an ADDRESS_TYPE (a pointer): only direct addresses are measured")
    node = _array(name, int(address), _typedef(db, typedef, origin), _dims(db, matrix_id), _column_major(db, layout_id))
    return node, _Root(_extension(db, ext_id), default_events(db, if_data_id), origin)


def _typedef(db: sqlite3.Connection, name: str, origin: str) -> _Type:
    row = db.execute("SELECT rid, size, address_type_id FROM typedef_structure WHERE name = ?", (name,)).fetchone()
    if row is None:
        row = db.execute("SELECT datatype, conversion, bit_mask_id, phys_unit_id, bit_operation_id, byte_order_id, "
                         "address_type_id FROM typedef_measurement WHERE name = ?", (name,)).fetchone()
        if row is not None and row[-1] is None:
            return _scalar(db, name, _ScalarRow(*row[:6]), origin)
    elif row[-1] is None:
        return _Type(int(row[1]), struct_rid=int(row[0]))
    if row is not None:
        raise BadInputError(f"typedef {name} in {origin} has an ADDRESS_TYPE (a pointer type): only direct "
                            "addresses are measured")
    for kind in ("typedef_characteristic", "typedef_axis", "typedef_blob"):
        if db.execute(f"SELECT 1 FROM {kind} WHERE name = ?", (name,)).fetchone():  # noqa: S608 (fixed names)
            raise BadInputError(f"{name} in {origin} is a {kind.upper()}: only TYPEDEF_MEASUREMENT and "
                                f"TYPEDEF_STRUCTURE members are measured")
    raise BadInputError(f"{origin}: typedef {name} is not defined")


def _dims(db: sqlite3.Connection, matrix_id: int | None) -> tuple[int, ...]:
    if matrix_id is None:
        return ()
    numbers = db.execute("SELECT numbers FROM matrix_dim_numbers WHERE rm_rid = ? ORDER BY position", (matrix_id,))
    return tuple(int(n) for (n,) in numbers if n > 1)  # 1.6 wrote all three, "MATRIX_DIM 4 1 1"


def _column_major(db: sqlite3.Connection, layout_id: int | None) -> bool:
    return _value(db, 'SELECT "indexMode" FROM layout WHERE rid = ?', layout_id) == "COLUMN_DIR"


def _extension(db: sqlite3.Connection, ext_id: int | None) -> int:
    return int(_value(db, "SELECT extension FROM ecu_address_extension WHERE rid = ?", ext_id) or 0)


def _value(db: sqlite3.Connection, query: str, key: int | None):
    if key is None:
        return None
    row = db.execute(query, (key,)).fetchone()
    return row[0] if row else None


def default_events(db: sqlite3.Connection, if_data_id: int | None) -> tuple[int, ...]:
    """The FIXED_EVENT_LIST or DEFAULT_EVENT_LIST of an object's IF_DATA XCP (read from the raw text)."""
    if if_data_id is None:
        return ()
    for (text,) in db.execute("SELECT raw FROM ifdata WHERE _association_id = ?", (if_data_id,)):
        match = _FIXED_EVENTS.search(text or "") or _DEFAULT_EVENTS.search(text or "")
        if match:
            return tuple(int(n, 0) for n in _EVENT_NUMBER.findall(match.group(1)))
    return ()
