"""First start on a large A2L: only the blocks a recording needs, cut out of the file for pya2ldb.

pya2ldb parses a 50,000-measurement A2L in ~85 s of CPU (benchmarks/bench_a2l.py), while a
recorder needs a handful of MEASUREMENTs, their COMPU_METHODs, units and typedefs, and the
module's MOD_PAR, MOD_COMMON, A2ML and IF_DATA. So a first start cuts those blocks out of the
text into a small A2L and lets pya2ldb parse that one (the same database, read by the same code
as the full cache); the full file is parsed into the cache by a background process
(``daq/a2l/background.py``) for the next start and for ``daq a2l info/find``, which then checks
the entries read from the cut-out file against its own.

Hand-written because no library splits an A2L into its blocks without parsing all of them
(pya2ldb and pya2l's parser are whole-file). It understands only the block structure: quoted
strings, comments, ``/begin KIND NAME`` ... ``/end KIND``; the meaning of every kept block is
still pya2ldb's. Which blocks are kept: the wanted names (and their INSTANCE or array before
``.`` or ``[``), then, until nothing new, every block of a referable kind (COMPU_METHOD, UNIT,
TYPEDEF_*, RECORD_LAYOUT, ...) whose name appears as a word in a kept block. Keeping too much
costs only parse time; what lies between the blocks (an ``/include`` of the A2ML) is kept.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

# a block's name may follow comments (Embedded Coder writes "/begin MEASUREMENT\n/* Name */ BMU_RealSOH")
_TOKEN = re.compile(rb'"(?:[^"\\]|\\.)*"|/\*.*?\*/|//[^\n]*|/begin\s+(\w+)(?:(?:\s|/\*.*?\*/|//[^\n]*)+'
                    rb'("(?:[^"\\]|\\.)*"|[^\s/"]\S*))?|/end\s+(\w+)', re.S)
_INCLUDE = re.compile(rb'/include\s+"?([^"\s]+)"?')
_WORD = re.compile(rb"[A-Za-z_][\w.]*")
_BRACKETED = re.compile(rb"[A-Za-z_][\w.]*\[[\w.\[\]]*")  # names with brackets: "CU_LOG[2].93", "CU_ID[5]"
_STRIP = re.compile(rb'"(?:[^"\\]|\\.)*"|/\*.*?\*/|//[^\n]*', re.S)
WANTED_KINDS = (b"MEASUREMENT", b"INSTANCE", b"CHARACTERISTIC")
# Module-level blocks only kept when wanted or referenced; every other kind (MOD_PAR, MOD_COMMON,
# A2ML, IF_DATA, ...) is kept as it is.
REFERABLE_KINDS = (b"COMPU_METHOD", b"COMPU_TAB", b"COMPU_VTAB", b"COMPU_VTAB_RANGE", b"UNIT", b"RECORD_LAYOUT",
                   b"TYPEDEF_STRUCTURE", b"TYPEDEF_MEASUREMENT", b"TYPEDEF_CHARACTERISTIC", b"TYPEDEF_AXIS",
                   b"TYPEDEF_BLOB", b"AXIS_PTS", b"BLOB", b"TRANSFORMER")
DROPPED_KINDS = (b"FUNCTION", b"GROUP", b"FRAME", b"USER_RIGHTS", b"VARIANT_CODING")
_SELECTABLE = set(WANTED_KINDS) | set(REFERABLE_KINDS) | set(DROPPED_KINDS)


class ScanError(ValueError):
    """The text's block structure is not what the scan understands: parse the file whole instead."""


@dataclass
class _Block:
    kind: bytes
    name: bytes
    start: int
    end: int


def module_blocks(text: bytes) -> list[_Block]:
    """The MODULE's direct children (blocks at depth 3: PROJECT > MODULE > child), in file order."""
    stack: list[bytes] = []
    children: list[_Block] = []
    opened: tuple[bytes, bytes, int] | None = None
    for match in _TOKEN.finditer(text):
        begin, name, end = match.group(1), match.group(2), match.group(3)
        if begin:
            if len(stack) == 2:
                opened = (begin, (name or b"").strip(b'"'), match.start())
            stack.append(begin)
        elif end:
            if end not in stack:  # "KEYWORD ... /end KEYWORD" without its /begin, as pya2ldb accepts
                continue
            if end in stack[:2] and len(stack) > stack.index(end) + 1:  # MODULE closed over an open child
                raise ScanError(f"/end {end.decode(errors='replace')} closes {stack[-1].decode(errors='replace')}")
            while stack.pop() != end:  # an inner block left open is closed with its parent
                pass
            if len(stack) == 2 and opened is not None:
                children.append(_Block(opened[0], opened[1], opened[2], match.end()))
                opened = None
    if stack or not children:
        raise ScanError("no complete /begin PROJECT ... /begin MODULE")
    return children


def cut_a2l(text: bytes, names: list[str], folder: Path) -> bytes:
    """An A2L with the module-level blocks of ``text`` that a recording of ``names`` reads;
    ``/include``s (an A2ML, usually) are kept, made absolute from ``folder``, the A2L's."""
    children = module_blocks(text)
    index: dict[bytes, list[int]] = {}
    for position, block in enumerate(children):
        if block.kind in _SELECTABLE:
            index.setdefault(block.name, []).append(position)
    keep = {p for n in _roots(names) for p in index.get(n, []) if children[p].kind in WANTED_KINDS}
    todo = list(keep)
    while todo:
        block = children[todo.pop()]
        body = _STRIP.sub(b" ", text[block.start:block.end])
        for word in set(_WORD.findall(body)) | set(_BRACKETED.findall(body)):
            for p in index.get(word, []):
                if p not in keep and children[p].kind in REFERABLE_KINDS:
                    keep.add(p)
                    todo.append(p)
    parts, at = [], 0
    for position, block in enumerate(children):
        parts.append(text[at:block.start])  # what lies between blocks: whitespace, comments, /include
        if block.kind not in _SELECTABLE or position in keep:
            parts.append(text[block.start:block.end])
        at = block.end
    parts.append(text[at:])
    return _INCLUDE.sub(lambda m: b'/include "' + str(folder.resolve() / m.group(1).decode("latin-1")).encode()
                        + b'"', b"".join(parts))


def _roots(names: list[str]) -> set[bytes]:
    """Each name, and what it is an element or member of: ``params.delay_us`` -> params, ``x[3]`` -> x."""
    roots = set()
    for name in names:
        for cut in [m.start() for m in re.finditer(r"[.\[]", name)] + [len(name)]:
            roots.add(name[:cut].encode("latin-1"))
    return roots
