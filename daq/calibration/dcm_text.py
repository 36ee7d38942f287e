"""A DCM file's text as other tools write it: its encoding, its lines, the words and numbers on them.

Hand-written with the reader (``daq.calibration.dcm``). What the files in the wild hold, and why each rule:

- encoding: a UTF-8 byte order mark (ANTLR DCM grammar test files); the ``* encoding="gb2312"`` comment that
  ETAS CDM writes first (``UTF-8``, ``gb2312``, ``euc-kr`` seen); else UTF-8 when the bytes are UTF-8, else
  Windows-1252 (INCA's latin umlauts and the degree sign), else latin-1, which decodes any byte;
- lines end at ``\\r\\n``, ``\\n`` or ``\\r`` only: ``str.splitlines`` also breaks at a form feed, which
  ASCET writes inside its header's paths (``c:ETASLogFilesASCET\\x0cilein.log``);
- a ``"string"`` is one word, ``\\"`` in it a quote (the ANTLR grammar's escape; a backslash alone stays, as
  in ASCET's Windows paths), an unclosed one runs to the line's end; an unquoted word starting with ``*``,
  ``!`` or ``//`` after the first starts a comment to the line's end;
- numbers as the format's grammar has them (``12``, ``-.5``, ``1.0E+03``), ``true``/``false`` (1 and 0) and
  ``nan``/``inf`` (a float32 in an image may hold them, and ``--save`` writes them so); hex, ``1e999`` or a decimal
  comma are refused, not guessed. Whole numbers stay integers (a uint64 exact).
"""

from __future__ import annotations

import codecs
import math
import re

from coldphase.errors import BadInputError

LINE_BREAK = re.compile(r"\r\n|\r|\n")
_WORD = re.compile(r'"((?:[^"\\]|\\.)*)"?|(\S+)')
_SPECIAL = re.compile(r"[-+]?(?:nan|inf)", re.IGNORECASE)
_NUMBER = re.compile(rf"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|{_SPECIAL.pattern}", re.IGNORECASE)
_INTEGER = re.compile(r"[-+]?\d+")
_DECLARED = re.compile(rb'^\*[ \t]*encoding[ \t]*=[ \t]*"([^"\r\n]+)"', re.MULTILINE)
_BOOLEANS = {"true": 1, "false": 0}
UTF8_HEADER = '* encoding="UTF-8"'


def decode(raw: bytes) -> str:
    """The file's text in the encoding it declares or has (see the module's docstring)."""
    if raw.startswith(codecs.BOM_UTF8):
        return raw[len(codecs.BOM_UTF8):].decode("utf-8", errors="replace")
    declared = _DECLARED.search(raw[:4096])
    candidates = [declared.group(1).decode("ascii", errors="replace")] if declared else []
    for encoding in [*candidates, "utf-8", "cp1252"]:
        try:
            return raw.decode(encoding)
        except (LookupError, UnicodeDecodeError):
            continue
    return raw.decode("latin-1")


def words(line: str) -> list[str]:
    """The words of a line without its comment: a quoted string is one word, its quotes taken off."""
    out: list[str] = []
    for match in _WORD.finditer(line):
        quoted, plain = match.groups()
        if plain is None:
            out.append((quoted or "").replace('\\"', '"'))
        elif out and plain.startswith(("*", "!", "//")):
            break
        else:
            out.append(plain)
    return out


def numbers(items: list[str], where: str) -> list[float | int]:
    """Whole numbers as integers (exact up to 64 bits), the others as floats; ``true``/``false`` as 1/0."""
    out: list[float | int] = []
    for item in items:
        if item in _BOOLEANS:
            out.append(_BOOLEANS[item])
        elif _INTEGER.fullmatch(item) and abs(int(item)) < 2**64:
            out.append(int(item))
        elif _NUMBER.fullmatch(item) and (math.isfinite(float(item)) or _SPECIAL.fullmatch(item)):
            out.append(float(item))  # 1e999 is not a number a tool wrote: it overflows to inf
        else:
            raise BadInputError(f"{where}: expected numbers, not {' '.join(items)!r}")
    return out


def encoding(text: str) -> str:
    """How a DCM text the writer made is stored: latin-1 as INCA reads it, UTF-8 when it says so first."""
    return "utf-8" if text.startswith(UTF8_HEADER) else "latin-1"
