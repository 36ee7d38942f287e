"""A damaged A2L as one line: the file, the line and what is wrong.

pya2ldb's parser (C++) does not raise on a syntax error: it logs ``[error] Invalid token :
[@594='MEASUREMENT',<115>,74:7]`` through spdlog straight to file descriptor 1, skips what it
cannot read and returns a partial database (a missing ``/end MEASUREMENT`` loses every
MEASUREMENT after it). Nothing in its Python API reports the error, so ``captured_output``
catches that output while it parses and ``parse_error`` reads the first error and its line from
it. pya2ldb's line is where its parser noticed (the next block after a missing ``/end``, a token
after an open quote), so ``explain`` then looks at the file's block structure itself to name the
block left open or the quote that runs on; hand-written because no library reports A2L
structure errors with their lines (the same tokens as ``daq/a2l/scan.py``'s cut-out). ``a2ml_unclosed``
looks at the A2ML block before pya2ldb does: its AML parser (1.0.355) loops forever on a
``taggedunion``/``struct`` whose ``{`` is not closed before ``/end A2ML``. ``quiet_pya2l``
silences what pya2l logs itself, for the same reason: the error is named here in one line.
"""

from __future__ import annotations

import bisect
import contextlib
import logging
import os
import re
import sys
import tempfile
from collections.abc import Iterator

_ERROR = re.compile(r"\[error\]\s*(.*)")
_POSITION = re.compile(r",<\d+>,(\d+):\d+\]|\[(\d+):\d+\]")  # a token's [@N='text',<type>,LINE:COL], or [LINE:COL]
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|/\*.*?\*/|//[^\n]*|/begin\s+(\w+)\s*("(?:[^"\\]|\\.)*"|[^\s"/]+)?|/end\s+(\w+)',
                    re.S)
_TOKEN_TEXT = re.compile(r"\[@\d+='(.*?)',<\d+>,\d+:(\d+)\]")
_KEEP = 160  # characters of pya2ldb's message kept (a token may hold the rest of the file)


@contextlib.contextmanager
def captured_output() -> Iterator[list[str]]:
    """What is written to file descriptors 1 and 2 meanwhile (C++ code's included: pya2ldb's spdlog
    logger writes to stdout), as one string in the list."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), 1)
        os.dup2(capture.fileno(), 2)
        out: list[str] = []
        try:
            yield out
        finally:
            for fd, stream in ((1, sys.stdout), (2, sys.stderr)):
                stream.flush()
                os.dup2(saved[fd - 1], fd)
                os.close(saved[fd - 1])
            capture.seek(0)
            out.append(capture.read().decode("utf-8", errors="replace"))


def parse_error(log: str) -> tuple[int | None, str] | None:
    """(line, message) of pya2ldb's first logged error, None when it logged none."""
    match = _ERROR.search(log)
    if match is None:
        return None
    end = log.find("\n[", match.end())  # a token's text may span lines: up to the next log line
    text = log[match.start(1):end if end >= 0 else len(log)]
    position = _POSITION.search(text)
    line = None
    if position:
        line, text = int(position.group(1) or position.group(2)), text[:position.end()]
    text = _TOKEN_TEXT.sub(lambda m: f"{m.group(1)!r} (column {m.group(2)})", " ".join(text.split()))
    return line, text if len(text) <= _KEEP else text[:_KEEP] + " ..."


def explain(text: str) -> tuple[int, str] | None:
    """The first block left open or quote that runs on in ``text``, with its line; None if the
    block structure is sound."""
    lines = [m.start() for m in re.finditer("\n", text)]
    line_of = lambda offset: bisect.bisect_right(lines, offset) + 1  # noqa: E731
    stack: list[tuple[str, str, int]] = []
    for match in _TOKEN.finditer(text):
        token, begin, name, end = match.group(0), match.group(1), match.group(2), match.group(3)
        if token.startswith('"') and "\n" in token and re.search(r"/(begin|end)\s", token):
            return line_of(match.start()), (f"the string opened here runs on to line {line_of(match.end())}: "
                                            "a closing quote is missing")
        if begin:
            here = line_of(match.start())
            open_same = next((s for s in stack if s[0] == begin), None)
            if open_same is not None:
                return open_same[2], (f"{begin} {open_same[1]} has no /end {begin} before the "
                                      f"/begin {begin} {(name or '').strip(chr(34))} on line {here}")
            stack.append((begin, (name or "").strip('"'), here))
        elif end and any(s[0] == end for s in stack):
            if stack[-1][0] != end:
                kind, block, line = stack[-1]
                return line, f"{kind} {block} has no /end {kind} (/end {end} on line {line_of(match.start())})"
            stack.pop()
    if stack:
        kind, block, line = stack[-1]
        return line, f"{kind} {block} has no /end {kind} (the file ends first)"
    return None


_A2ML = re.compile(r"/begin\s+A2ML\b(.*?)/end\s+A2ML", re.S)
_A2ML_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|/\*.*?\*/|//[^\n]*|[{}]', re.S)


def a2ml_unclosed(text: str) -> tuple[int, str] | None:
    """The first ``{`` of an A2ML block that is not closed before its ``/end A2ML``, with its line
    (ASAM MCD-2 MC 1.7, 3.3: every struct, taggedstruct, taggedunion and enum body is ``{ ... }``)."""
    for block in _A2ML.finditer(text):
        opened: list[int] = []
        for token in _A2ML_TOKEN.finditer(block.group(1)):
            if token.group(0) == "{":
                opened.append(block.start(1) + token.start())
            elif token.group(0) == "}" and opened:
                opened.pop()
        if opened:
            line = text.count("\n", 0, opened[0]) + 1
            end = text.count("\n", 0, block.end()) + 1
            return line, (f"the A2ML's '{{' here has no '}}' before /end A2ML on line {end} "
                          f"({len(opened)} left open)")
    return None


def quiet_pya2l() -> None:
    """pya2l logs (through rich) each IF_DATA tag and formula it cannot read; what the recorder needs
    is checked here and named in one line instead."""
    for name in list(logging.root.manager.loggerDict):
        if name == "pya2l" or name.startswith("pya2l."):
            logging.getLogger(name).disabled = True
