"""COMPU_METHODs (ASAM MCD-2 MC 1.7, 5.4.1): raw ECU values -> physical values and back, on whole arrays.

Read from pya2ldb's database with plain SQL (``daq/a2l/cache.py`` says why) and
evaluated with numpy: pya2l's own function classes cannot be imported without its
ORM (1.7 s, more than the cached start may take). The formulas are the standard's:
LINEAR phys = a*int + b; RAT_FUNC int = (a*p^2 + b*p + c) / (d*p^2 + e*p + f), solved
for p where it has one solution (a = d = 0); TAB_INTP interpolates between the pairs
and, outside them, gives the COMPU_TAB's DEFAULT_VALUE_NUMERIC where it has one (as pya2l
does, and the ASAM demo A2L's comment asks), else holds the border values; TAB_NOINTP
takes the pair of the raw value (DEFAULT_VALUE_NUMERIC, else NaN, for the rest). Whether
a table interpolates is its COMPU_TAB's own ConversionType (what pya2l reads), also where
the COMPU_METHOD that refers to it says the other; TAB_VERB keeps the raw number (its
texts are listed by ``daq a2l info``). FORM goes through pya2l's ASAM formula
interpreter, imported only when a FORM is measured. ``to_raw`` is the way back for a
calibration write (``A2lDatabase.conversion``), so that ``daq calibrate`` need not import
pya2l for it. tests/xcp/test_a2l_corpus.py checks every kind against pya2l's classes.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field

import numpy as np

from coldphase.errors import BadInputError
from daq.a2l.errors import quiet_pya2l

KINDS = ("IDENTICAL", "LINEAR", "RAT_FUNC", "TAB_INTP", "TAB_NOINTP", "TAB_VERB", "FORM")


@dataclass(frozen=True)
class Conversion:
    """One COMPU_METHOD, ready to apply; ``NO_COMPU_METHOD`` is the identity."""

    name: str
    kind: str
    unit: str = ""
    coeffs: tuple[float, ...] = ()
    table: tuple[tuple[float, float], ...] = ()  # TAB_INTP / TAB_NOINTP (in, out), sorted by in
    default: float = float("nan")
    texts: tuple[tuple[float, float, str], ...] = field(default=(), compare=False)  # TAB_VERB (low, high, text)
    formula: str = ""
    constants: tuple[tuple[str, str], ...] = field(default=(), compare=False)  # MOD_PAR SYSTEM_CONSTANTs

    def to_physical(self, raw: np.ndarray) -> np.ndarray:
        x = np.asarray(raw, dtype=np.float64)
        if self.kind in ("IDENTICAL", "TAB_VERB"):
            return x
        if self.kind == "LINEAR":
            return self.coeffs[0] * x + self.coeffs[1]
        if self.kind == "RAT_FUNC":
            _, b, c, _, e, f = self.coeffs
            return (c - f * x) / (e * x - b)
        if self.kind == "TAB_INTP":
            ins, outs = zip(*self.table)
            inside = np.interp(x, ins, outs)
            if np.isnan(self.default):
                return inside
            return np.where((x < ins[0]) | (x > ins[-1]), self.default, inside)
        if self.kind == "TAB_NOINTP":
            keys, values = (np.array(v) for v in zip(*self.table))
            where = np.clip(np.searchsorted(keys, x), 0, len(keys) - 1)
            return np.where(keys[where] == x, values[where], self.default)
        return self._formula(x)

    def to_raw(self, physical: np.ndarray) -> np.ndarray:
        """Physical values -> the ECU's raw numbers (unrounded), for a write: the kinds' inverses; a
        value a table cannot produce or a FORM is a BadInputError (no formula inverse is read)."""
        p = np.asarray(physical, dtype=np.float64)
        if self.kind in ("IDENTICAL", "TAB_VERB"):
            return p
        if self.kind == "LINEAR":
            if self.coeffs[0] == 0:
                raise BadInputError(f"COMPU_METHOD {self.name}: LINEAR with a = 0 cannot be written")
            return (p - self.coeffs[1]) / self.coeffs[0]
        if self.kind == "RAT_FUNC":  # the standard's direction: int = (a*p^2 + b*p + c) / (d*p^2 + e*p + f)
            a, b, c, d, e, f = self.coeffs
            return (a * p * p + b * p + c) / (d * p * p + e * p + f)
        if self.kind == "TAB_INTP":
            ins, outs = (np.array(v) for v in zip(*self.table))
            if np.all(np.diff(outs) > 0):
                return np.interp(p, outs, ins)
            if np.all(np.diff(outs) < 0):
                return np.interp(p, outs[::-1], ins[::-1])
        if self.kind == "TAB_NOINTP":
            ins, outs = (np.array(v) for v in zip(*self.table))
            found = np.array([ins[np.flatnonzero(outs == v)[0]] if np.any(outs == v) else np.nan for v in p.ravel()])
            if not np.isnan(found).any():
                return found.reshape(p.shape)
            raise BadInputError(f"COMPU_METHOD {self.name}: {p.ravel()[np.isnan(found)][0]:g} is not among the "
                                f"values of its table")
        raise BadInputError(f"COMPU_METHOD {self.name} ({self.kind}) cannot be inverted for a write")

    def _formula(self, x: np.ndarray) -> np.ndarray:
        from pya2l.functions import Formula  # 1.7 s: only for a FORM actually measured

        quiet_pya2l()  # it logs a formula it cannot evaluate, and returns []
        try:
            result = np.asarray(Formula(self.formula, system_constants=dict(self.constants)).int_to_physical(x),
                                dtype=np.float64)
        except (ImportError, KeyError, ValueError) as error:  # pya2ldb[compute] missing, unknown sysc(...)
            raise BadInputError(f"COMPU_METHOD {self.name}: FORM {self.formula!r} cannot be evaluated "
                                f"({type(error).__name__}: {error})") from None
        if result.size not in (1, x.size):
            raise BadInputError(f"COMPU_METHOD {self.name}: FORM {self.formula!r} cannot be evaluated "
                                f"(pya2l's formula interpreter rejects it)")
        return np.broadcast_to(result, x.shape).copy()

    def describe(self) -> str:
        """One line for ``daq a2l info``: the kind and its parameters."""
        if self.kind == "LINEAR":
            a, b = self.coeffs
            return f"LINEAR {a:g}*x {'-' if b < 0 else '+'} {abs(b):g}"
        if self.kind == "RAT_FUNC":
            return "RAT_FUNC " + " ".join(f"{c:g}" for c in self.coeffs)
        if self.kind in ("TAB_INTP", "TAB_NOINTP"):
            default = "" if np.isnan(self.default) else f", default {self.default:g}"
            return f"{self.kind} {len(self.table)} pairs{default}"
        if self.kind == "TAB_VERB":
            return "TAB_VERB " + ", ".join(f"{low:g}={text}" for low, _, text in self.texts[:6]) + (
                ", ..." if len(self.texts) > 6 else "")
        return f"FORM {self.formula}" if self.kind == "FORM" else self.kind


IDENTITY = Conversion("NO_COMPU_METHOD", "IDENTICAL")


def read_conversion(db: sqlite3.Connection, name: str, origin: str) -> Conversion:
    """The COMPU_METHOD ``name``; unknown names and kinds are one-line BadInputErrors."""
    if name == "NO_COMPU_METHOD":
        return IDENTITY
    row = db.execute('SELECT rid, "conversionType", unit FROM compu_method WHERE name = ?', (name,)).fetchone()
    if row is None:
        raise BadInputError(f"{origin}: COMPU_METHOD {name} is not defined")
    rid, kind, unit = row
    if kind not in KINDS:
        raise BadInputError(f"{origin}: COMPU_METHOD {name} is {kind}; the kinds are {', '.join(KINDS)}")
    where = f"{origin}: COMPU_METHOD {name} ({kind})"
    if kind == "LINEAR":
        return Conversion(name, kind, unit, _coeffs(db, "SELECT a, b FROM coeffs_linear", rid, where))
    if kind == "RAT_FUNC":
        coeffs = _coeffs(db, "SELECT a, b, c, d, e, f FROM coeffs", rid, where)
        if coeffs[0] or coeffs[3] or (coeffs[1] == 0 and coeffs[4] == 0):
            raise BadInputError(f"{where}: COEFFS {' '.join(f'{c:g}' for c in coeffs)} have no unique inverse "
                                f"(a quadratic or a constant); only a = d = 0 can be measured")
        return Conversion(name, kind, unit, coeffs)
    if kind == "FORM":
        formula = db.execute("SELECT f_x FROM formula WHERE _compu_method_rid = ?", (rid,)).fetchone()
        if formula is None:
            raise BadInputError(f"{where} has no FORMULA")
        constants = tuple(db.execute("SELECT name, value FROM system_constant"))
        conversion = Conversion(name, kind, unit, formula=formula[0], constants=constants)
        try:
            conversion.to_physical(np.ones(1))  # a formula that cannot be evaluated fails here, before DAQ starts
        except BadInputError as error:
            raise BadInputError(f"{origin}: {error}") from None
        return conversion
    if kind in ("TAB_INTP", "TAB_NOINTP", "TAB_VERB"):
        return _table(db, name, kind, unit, rid, where)
    return Conversion(name, kind, unit)


def _coeffs(db: sqlite3.Connection, query: str, rid: int, where: str) -> tuple[float, ...]:
    row = db.execute(query + " WHERE _compu_method_rid = ?", (rid,)).fetchone()
    if row is None:
        raise BadInputError(f"{where} has no coefficients")
    return tuple(float(v) for v in row)


def _table(db: sqlite3.Connection, name: str, kind: str, unit: str, rid: int, where: str) -> Conversion:
    ref = db.execute('SELECT "conversionTable" FROM compu_tab_ref WHERE _compu_method_rid = ?', (rid,)).fetchone()
    if ref is None:
        raise BadInputError(f"{where} has no COMPU_TAB_REF")
    if kind == "TAB_VERB":
        return Conversion(name, kind, unit, texts=_verbal(db, ref[0], where))
    tab = db.execute('SELECT rid, "conversionType" FROM compu_tab WHERE name = ?', (ref[0],)).fetchone()
    if tab is None:
        raise BadInputError(f"{where}: COMPU_TAB {ref[0]} is not defined")
    if tab[1] in ("TAB_INTP", "TAB_NOINTP"):
        kind = tab[1]  # the table's own kind decides (ASAP2_Demo_V161's CM.TAB_NOINTP.DEFAULT_VALUE says TAB_INTP)
    pairs = tuple(sorted((float(a), float(b)) for a, b in db.execute(
        'SELECT "inVal", "outVal" FROM compu_tab_pair WHERE ct_rid = ?', (tab[0],))))
    if not pairs:
        raise BadInputError(f"{where}: COMPU_TAB {ref[0]} has no pairs")
    default = db.execute("SELECT display_value FROM default_value_numeric WHERE _compu_tab_rid = ?",
                         (tab[0],)).fetchone()
    return Conversion(name, kind, unit, table=pairs, default=float(default[0]) if default else float("nan"))


def _verbal(db: sqlite3.Connection, table: str, where: str) -> tuple[tuple[float, float, str], ...]:
    tab = db.execute("SELECT rid FROM compu_vtab WHERE name = ?", (table,)).fetchone()
    if tab is not None:
        return tuple((float(v), float(v), str(t)) for v, t in db.execute(
            'SELECT "inVal", "outVal" FROM compu_vtab_pair WHERE ct_rid = ? ORDER BY position', (tab[0],)))
    tab = db.execute("SELECT rid FROM compu_vtab_range WHERE name = ?", (table,)).fetchone()
    if tab is None:
        raise BadInputError(f"{where}: COMPU_VTAB {table} is not defined")
    return tuple((float(lo), float(hi), str(t)) for lo, hi, t in db.execute(
        'SELECT "inValMin", "inValMax", "outVal" FROM compu_vtab_range_triple WHERE ct_rid = ? ORDER BY position',
        (tab[0],)))
