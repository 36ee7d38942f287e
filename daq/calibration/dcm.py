"""DCM (DAMOS "Datenkonservierung" exchange format 2.0), read and written by hand.

Written here because no maintained Python library reads and writes it: the one package on
PyPI (``dcmfile-parser`` 0.0.2, 2023) only parses, and DCM is a small line format. Read as ETAS's
technical note describes it and as the files other tools wrote have it (ETAS CDM/INCA, ASCET, Matlab's
mat2dcm, the ANTLR grammar's test file; ``benchmarks/bench_dcm.py``): FESTWERT (WERT or TEXT),
FESTWERTEBLOCK (``N`` or ``N @ M``), KENNLINIE / FESTKENNLINIE / GRUPPENKENNLINIE (ST/X and WERT),
KENNFELD / FESTKENNFELD / GRUPPENKENNFELD (ST/X, then per row ST/Y and WERT), values and axes over as many
lines as a tool splits them; STUETZSTELLENVERTEILUNG, a shared axis, is the axis of the group curves and
maps that name it (``*SSTX``/``*SSTY``) where they give no ST/X or ST/Y of their own, and is checked
against them where they do. LANGNAME and EINHEIT_X/Y/W are kept; FUNKTION, DISPLAYNAME, VAR and the
header, FUNKTIONEN, VARIANTENKODIERUNG and MODULKOPF lines carry nothing a parameter needs. Encodings,
line ends, words and numbers: ``daq.calibration.dcm_text``.

What a parameter of this project cannot hold, a block of text values or on a text axis (ST_TX/X), a
TEXTSTRING, is skipped and named in one note (file, line, block, why), and so is the first of two blocks
of one name (the last is read); a malformed block is one line naming the file and line, never a part of
the file read.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coldphase.errors import BadInputError, os_reason
from daq.calibration import dcm_text
from daq.calibration.params import Parameter

_CURVES = ("KENNLINIE", "FESTKENNLINIE", "GRUPPENKENNLINIE")
_MAPS = ("KENNFELD", "FESTKENNFELD", "GRUPPENKENNFELD")
_AXIS = "STUETZSTELLENVERTEILUNG"
_BLOCKS = ("FESTWERT", "FESTWERTEBLOCK", "TEXTSTRING", _AXIS, *_CURVES, *_MAPS)
_SKIPPED = ("FUNKTIONEN", "VARIANTENKODIERUNG")  # blocks up to their END
_ONE_LINE = ("KONSERVIERUNG_FORMAT", "MODULKOPF")  # MODULKOPF has no END: each line stands alone


@dataclass
class _Block:
    keyword: str
    name: str
    dims: list[int]
    line: int
    values: list[float | int] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    x: list[float | int] = field(default_factory=list)
    y: list[float | int] = field(default_factory=list)
    text_axes: dict[str, list[str]] = field(default_factory=dict)
    rows: list[int] = field(default_factory=list)  # a map's values per ST/Y
    shared: dict[str, str] = field(default_factory=dict)  # axis letter -> its STUETZSTELLENVERTEILUNG
    units: dict[str, str] = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class DcmData:
    """What a DCM file holds for this project: its parameters in file order, and one note per skipped block."""

    parameters: list[Parameter]
    notes: list[str]


def _header(words: list[str], where: str, line: int) -> _Block:
    keyword, rest = words[0], words[1:]
    if not rest:
        raise BadInputError(f"{where}: {keyword} without a name")
    sizes = rest[1:]
    if not all(w == "@" or w.isdigit() for w in sizes) or (sizes and sizes[-1] == "@"):
        raise BadInputError(f"{where}: {keyword} {rest[0]}: sizes must be whole numbers")
    return _Block(keyword, rest[0], [int(w) for w in sizes if w != "@"], line)


def _add_line(block: _Block, words: list[str], where: str) -> None:
    key, rest = words[0], words[1:]
    if key in ("WERT", "TEXT"):
        if key == "WERT":
            block.values += dcm_text.numbers(rest, where)
        else:
            block.texts += rest
        if block.rows:
            block.rows[-1] += len(rest)
    elif key in ("ST/X", "ST/Y"):
        points = dcm_text.numbers(rest, where)
        (block.x if key == "ST/X" else block.y).extend(points)
        block.rows += [0] * len(points) if key == "ST/Y" else []
    elif key in ("ST_TX/X", "ST_TX/Y"):
        block.text_axes.setdefault(key[-1], []).extend(rest)
        block.rows += [0] * len(rest) if key == "ST_TX/Y" else []
    elif key == "LANGNAME":
        block.description = " ".join(rest)
    elif key in ("EINHEIT_W", "EINHEIT_X", "EINHEIT_Y"):
        block.units[key[-1]] = " ".join(rest)
    # FUNKTION, DISPLAYNAME, VAR, LANGNAME_X and others carry nothing a parameter needs


class _Reader:
    """The blocks of one file, line by line."""

    def __init__(self, origin: str) -> None:
        self.origin = origin
        self.blocks: list[_Block] = []
        self.block: _Block | None = None
        self.skipping: tuple[str, int] | None = None

    def line(self, number: int, raw: str) -> None:
        text = raw.strip()
        if not text:
            return
        if text[0] in "*!.":
            if self.block is not None and text[:5] in ("*SSTX", "*SSTY") and len(text.split()) > 1:
                self.block.shared[text[4]] = text[5:].split()[0]
            return
        words = dcm_text.words(text)
        where = f"{self.origin} line {number}"
        if self.skipping is not None:
            self._skip(words[0], number)
        elif self.block is None:
            self._top(words, where, number)
        elif words[0] == "END":
            self.blocks.append(self.block)
            self.block = None
        elif words[0] in _BLOCKS or words[0] in _SKIPPED:
            b = self.block
            raise BadInputError(f"{self.origin} line {b.line}: {b.keyword} {b.name} has no END before "
                                f"{words[0]} at line {number}")
        else:
            _add_line(self.block, words, where)

    def _skip(self, word: str, number: int) -> None:
        """A line of FUNKTIONEN or VARIANTENKODIERUNG (FKT, KRITERIUM): only END ends it, a block may not."""
        if self.skipping is not None and (word in _BLOCKS or word in _SKIPPED):
            raise BadInputError(f"{self.origin} line {self.skipping[1]}: {self.skipping[0]} has no END before "
                                f"{word} at line {number}")
        self.skipping = None if word == "END" else self.skipping

    def _top(self, words: list[str], where: str, number: int) -> None:
        if words[0] in _SKIPPED:
            self.skipping = (words[0], number)
        elif words[0] in _BLOCKS:
            self.block = _header(words, where, number)
        elif words[0] not in _ONE_LINE:
            raise BadInputError(f"{where}: {words[0]!r} is not a DCM block")

    def finish(self) -> list[_Block]:
        if self.block is not None:
            raise BadInputError(f"{self.origin} line {self.block.line}: {self.block.keyword} {self.block.name} "
                                f"has no END")
        if self.skipping is not None:
            raise BadInputError(f"{self.origin} line {self.skipping[1]}: {self.skipping[0]} has no END")
        return self.blocks


def load(text: str, origin: str = "DCM") -> DcmData:
    """Every parameter of a DCM text in file order, and a note naming each block skipped."""
    reader = _Reader(origin)
    for number, raw in enumerate(dcm_text.LINE_BREAK.split(text), 1):
        reader.line(number, raw)
    blocks = reader.finish()
    axes = {b.name: b for b in blocks if b.keyword == _AXIS}
    last = {b.name: b for b in blocks if b.keyword != _AXIS}
    parameters: list[Parameter] = []
    notes: list[str] = []
    for b in blocks:
        if b.keyword == _AXIS:
            _distribution(b, origin)
            continue
        why = _unusable(b, axes) or _again(b, last[b.name])
        if why:
            notes.append(f"{origin} line {b.line}: {b.keyword} {b.name} skipped: {why}")
        else:
            parameters.append(_parameter(b, axes, origin))
    return DcmData(parameters, notes + _axis_notes(blocks, axes, origin))


def _distribution(b: _Block, origin: str) -> None:
    """A STUETZSTELLENVERTEILUNG's points, checked against its size; MARC's exports give them as ST/Y."""
    if not b.x and not b.text_axes.get("X"):
        b.x, b.text_axes["X"] = b.y, b.text_axes.get("Y", [])
    count = len(b.x) or len(b.text_axes.get("X", []))
    _expect(count, (b.dims or [count])[0], f"{origin} line {b.line}: {b.keyword} {b.name} ST/X")


def _axis_notes(blocks: list[_Block], axes: dict[str, _Block], origin: str) -> list[str]:
    """One note for the distributions the curves and maps name, one for those none names."""
    named = {shared.name for b in blocks for name in b.shared.values() if (shared := _shared(axes, name))}
    notes = []
    for names, what in (([n for n in axes if n in named], "read as the axes of the curves and maps that name them"),
                        ([n for n in axes if n not in named], "skipped: no curve or map of the file names them")):
        if names:
            listed = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
            notes.append(f"{origin}: {len(names)} {_AXIS} ({listed}) {what}; a shared axis (an A2L AXIS_PTS) "
                         f"is not a parameter this project writes")
    return notes


def loads(text: str, origin: str = "DCM") -> list[Parameter]:
    """Every parameter of a DCM text, in file order (what a skipped block's note says: ``load``)."""
    return load(text, origin).parameters


def _unusable(b: _Block, axes: dict[str, _Block]) -> str:
    """Why a block holds nothing a parameter can: text values, a text axis, a string; "" when it can."""
    numbers = ", and a parameter of this project holds numbers"
    if b.keyword == "TEXTSTRING":
        return "a TEXTSTRING is a string" + numbers
    if b.texts and (b.keyword != "FESTWERT" or len(b.texts) > 1):
        return f"its values are text ({' '.join(repr(t) for t in b.texts[:3])})" + numbers
    for letter in ("X", "Y"):
        shared = _shared(axes, b.shared.get(letter))
        text = b.text_axes.get(letter) or (shared.text_axes.get("X") if shared and not _points(b, letter) else None)
        if text:
            return f"its {letter.lower()} axis is text ({' '.join(repr(t) for t in text[:3])})" + numbers
    return ""


def _again(b: _Block, last: _Block) -> str:
    """A name the file gives twice: the last block is the one read, as a tool that applies the file in order."""
    return f"the file gives {b.name} again at line {last.line}, which is read" if last is not b else ""


def _shared(axes: dict[str, _Block], name: str | None) -> _Block | None:
    """The STUETZSTELLENVERTEILUNG a ``*SSTX``/``*SSTY`` line names; ASCET names it ``distrib\\Module``."""
    if not name:
        return None
    return axes.get(name) or axes.get(name.split("\\")[0])


def _points(b: _Block, letter: str) -> list[float | int]:
    return b.x if letter == "X" else b.y


def _axis_points(b: _Block, letter: str, axes: dict[str, _Block], where: str) -> list[float | int]:
    """A curve's or map's x or y points: its own ST/X (ST/Y), else those of the shared axis it names."""
    own, name = _points(b, letter), b.shared.get(letter)
    shared = _shared(axes, name)
    if shared is None:
        if not own and name:
            raise BadInputError(f"{where}: no ST/{letter}, and its axis {name} (*SST{letter}) is not in the file")
        return own
    if own and (len(own) != len(shared.x) or not np.array_equal(np.asarray(own, float), np.asarray(shared.x, float))):
        raise BadInputError(f"{where}: its ST/{letter} {own[:6]} is not {_AXIS} {name}'s (line {shared.line}) "
                            f"{shared.x[:6]}")
    return own or shared.x


def _parameter(b: _Block, axes: dict[str, _Block], origin: str) -> Parameter:
    where = f"{origin} line {b.line}: {b.keyword} {b.name}"
    unit, text = b.units.get("W", ""), b.texts[0] if b.texts else None
    if b.keyword == "FESTWERT":
        if text is not None and not b.values:
            return Parameter(b.name, "value", np.array(np.nan), unit=unit, description=b.description, text=text)
        _expect(len(b.values), 1, where)
        return Parameter(b.name, "value", np.array(b.values[0]), unit=unit, description=b.description)
    if b.keyword == "FESTWERTEBLOCK":
        shape = tuple(reversed(b.dims)) if len(b.dims) == 2 else tuple(b.dims or [len(b.values)])
        _expect(len(b.values), int(np.prod(shape)), where)
        return Parameter(b.name, "block", np.array(b.values).reshape(shape), unit=unit, description=b.description)
    x = _axis_points(b, "X", axes, where)
    if b.keyword in _CURVES:
        (nx,) = b.dims[:1] or [len(x)]
        _expect(len(x), nx, where + " ST/X")
        _expect(len(b.values), nx, where)
        return Parameter(b.name, "curve", np.array(b.values), x=np.array(x), unit=unit,
                         unit_x=b.units.get("X", ""), description=b.description, fixed_axes=b.keyword == _CURVES[1])
    y = _axis_points(b, "Y", axes, where)
    nx, ny = b.dims if len(b.dims) == 2 else (len(x), len(y))
    _expect(len(x), nx, where + " ST/X")
    _expect(len(y), ny, where + " ST/Y")
    _expect(len(b.values), nx * ny, where)
    if b.rows and any(row != nx for row in b.rows):
        raise BadInputError(f"{where}: rows of {b.rows} values after each ST/Y where its size says {nx}")
    return Parameter(b.name, "map", np.array(b.values).reshape(ny, nx), x=np.array(x), y=np.array(y),
                     unit=unit, unit_x=b.units.get("X", ""), unit_y=b.units.get("Y", ""), description=b.description,
                     fixed_axes=b.keyword == _MAPS[1])


def _expect(got: int, want: int, where: str) -> None:
    if got != want:
        raise BadInputError(f"{where}: {got} values where its size says {want}")


def _q(text: str) -> str:
    """A quoted string; a quote in it as ``\\"``, the escape the format's grammar has (``dcm_text.words``)."""
    return '"' + text.replace('"', '\\"') + '"'


def _axis(p: Parameter, axis: np.ndarray | None) -> np.ndarray:
    """A curve's or map's axis: ``Parameter`` holds one for each (params.py and this reader fill it)."""
    if axis is None:
        raise ValueError(f"{p.name}: a {p.kind} without its axis")
    return axis


def _row(key: str, values: np.ndarray) -> list[str]:
    """``WERT``/``ST/X`` lines of at most 6 numbers, as calibration tools write them."""
    array = np.asarray(values)
    flat = [_number(v) for v in (array if array.dtype.kind in "iu" else array.astype(np.float64)).ravel().tolist()]
    return [f"   {key:<6}" + " ".join(flat[i:i + 6]) for i in range(0, len(flat), 6)] or [f"   {key}"]


def _number(value: float | int) -> str:
    """Integers exact; a whole float as an integer while it is one exactly (below 2**53), else as repr."""
    if isinstance(value, int):
        return str(value)
    number = float(value)
    return str(int(number)) if number.is_integer() and abs(number) < 2**53 else repr(number)


def dumps(parameters: list[Parameter], comment: str = "") -> str:
    """The DCM text of ``parameters``; one that latin-1 cannot hold (a LANGNAME in Chinese) says first that
    it is UTF-8, as ETAS CDM writes it (``dcm_text.encoding`` then stores it so)."""
    lines = [f"* {line}" for line in comment.splitlines()] + ["", "KONSERVIERUNG_FORMAT 2.0", ""]
    for p in parameters:
        lines += _block_lines(p) + ["END", ""]
    text = "\n".join(lines)
    try:
        text.encode("latin-1")
    except UnicodeEncodeError:
        return f"{dcm_text.UTF8_HEADER}\n{text}"
    return text


def _block_lines(p: Parameter) -> list[str]:
    fixed = "FEST" if p.fixed_axes else ""
    head = {"value": f"FESTWERT {p.name}", "curve": f"{fixed}KENNLINIE {p.name} {p.values.size}"}.get(p.kind, "")
    if p.kind == "block":  # FESTWERTEBLOCK NAME nx [@ ny]: ny rows (WERT lines) of nx values
        dims = p.values.shape
        head = f"FESTWERTEBLOCK {p.name} {dims[-1]}" + (f" @ {dims[0]}" if len(dims) == 2 else "")
    elif p.kind == "map":  # KENNFELD NAME nx ny
        head = f"{fixed}KENNFELD {p.name} {p.values.shape[1]} {p.values.shape[0]}"
    lines = [head, f"   LANGNAME {_q(p.description)}"]
    if p.kind in ("curve", "map"):
        lines.append(f"   EINHEIT_X {_q(p.unit_x)}")
    if p.kind == "map":
        lines.append(f"   EINHEIT_Y {_q(p.unit_y)}")
    lines.append(f"   EINHEIT_W {_q(p.unit)}")
    if p.kind == "value":
        return lines + ([f"   TEXT {_q(p.text)}"] if p.text is not None else _row("WERT", p.values))
    if p.kind in ("curve", "map"):
        lines += _row("ST/X", _axis(p, p.x))
    if p.kind == "map":
        for y, row in zip(_axis(p, p.y), p.values):
            lines += _row("ST/Y", np.array([y])) + _row("WERT", row)
        return lines
    return lines + _row("WERT", p.values)


def read_with_notes(path: Path) -> DcmData:
    """A DCM file's parameters and the notes naming each block skipped."""
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise BadInputError(f"cannot read {path}: {os_reason(error)}") from None
    return load(dcm_text.decode(raw), str(path))


def read(path: Path) -> list[Parameter]:
    """A DCM file's parameters; each block skipped is one note on stderr."""
    data = read_with_notes(path)
    for note in data.notes:
        print(f"note: {note}", file=sys.stderr)
    return data.parameters
