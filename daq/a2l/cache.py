"""The parsed A2L, kept on disk keyed by the file's SHA-256, so only the first start parses.

pya2ldb turns an A2L into an SQLite database (``.a2ldb``), which takes ~2 s for a small
file and ~90 s for 50,000 measurements (benchmarks/bench_a2l.py), and importing pya2l
itself costs ~1.7 s (SQLAlchemy's ORM). So pya2l runs only to build the database; every
start, the first included, then reads it with the standard library's sqlite3 (pya2ldb's
table layout, pinned by the version in the entry's name; tests/xcp/test_a2l_corpus.py
reads every kind of object back), which opens in milliseconds.

Where: ``$COLDPHASE_CACHE_DIR``, else ``$XDG_CACHE_HOME/coldphase``, else
``~/.cache/coldphase``, in ``a2l/<sha256>-v<format>-pya2ldb<version>/``: beside the A2L
was the other choice, but A2Ls often sit in read-only or shared folders, and the hash
key survives copies and renames. An entry is built in a temporary folder and renamed
into place, so two recorders starting at once never see half an entry; the newest
``KEEP`` entries are kept. With no writable cache folder the A2L is parsed into a
temporary folder for this run only (one warning).

pya2l's IF_DATA parser (the A2L's own A2ML) needs its ORM session: the module's
``IF_DATA XCP`` and each MEMORY_SEGMENT's IF_DATA are parsed while building and stored beside
the database (``xcp.json``, written last: an entry without it is incomplete and rebuilt).

A damaged A2L (pya2ldb logs a syntax error and goes on) is one BadInputError naming the file
and the line (``daq/a2l/errors.py``), and nothing of it is cached. The text is decoded as UTF-8
where it is valid UTF-8, else as latin-1 (``a2l_encoding``).
"""

from __future__ import annotations

import codecs
import contextlib
import hashlib
import io
import json
import logging
import os
import re
import shutil
import sqlite3
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path
from typing import Any

from coldphase.errors import BadInputError, os_reason
from daq.a2l.errors import a2ml_unclosed, captured_output, explain, parse_error, quiet_pya2l

FORMAT = 2  # bump when what is stored changes (2: text decoded as UTF-8 where it is, transports by instance)
KEEP = 8  # cache entries kept (a 50,000-measurement A2L takes ~17 MB)
LOUD_BYTES = 1 << 20  # a first parse of a larger A2L takes long enough to say so on stderr
SCAN_BYTES = 4 << 20  # a first start cuts a larger A2L down to what it records (~20 s of pya2ldb's parse)
CHECK_NAME = "scan-check.json"  # in an entry: the background parse's comparison with the cut-out read
log = logging.getLogger("daq.a2l")
_INCLUDE = re.compile(rb'/include\s+"?([^"\s]+)"?')


def cache_root() -> Path:
    if os.environ.get("COLDPHASE_CACHE_DIR"):
        return Path(os.environ["COLDPHASE_CACHE_DIR"]) / "a2l"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "coldphase" / "a2l"


def digest_a2l(path: Path) -> str:
    """SHA-256 of the file and of the files it ``/include``s; without ``/begin PROJECT`` it is not an A2L."""
    return _digest(path, utf8_check=False)[0]


def a2l_encoding(path: Path) -> str:
    """How to decode the A2L's text (and its includes'): "utf-8" where every byte sequence is valid
    UTF-8, else "latin-1". ASAM MCD-2 MC 1.7 allows UTF-8, older tools write ISO 8859-1, and
    pya2ldb assumes latin-1 unless told (UTF-8's "°" then reads "Â°"). A strict UTF-8 decode is
    exact where chardet (pya2ldb's encoding=None) guesses statistically and reads a 16 MB file in
    pure Python; latin-1 text with non-ASCII letters is practically never valid UTF-8."""
    return _digest(path)[1]


def _digest(path: Path, utf8_check: bool = True) -> tuple[str, str]:
    """(SHA-256, encoding); without ``utf8_check`` (every start's cache look-up) the text is not decoded."""
    sha = hashlib.sha256()
    seen, includes, utf8 = _hash_file(path, sha, utf8_check)
    if not seen:
        raise BadInputError(f"{path}: not an A2L file (no /begin PROJECT)")
    for name in sorted(includes):
        included = path.parent / name
        if included.is_file():  # a missing one is pya2l's to report
            sha.update(name.encode())
            utf8 = _hash_file(included, sha, utf8_check)[2] and utf8
    return sha.hexdigest(), "utf-8" if utf8 else "latin-1"


def _hash_file(path: Path, sha: Any, utf8_check: bool) -> tuple[bool, set[str], bool]:
    seen, tail = False, b""
    includes: set[str] = set()
    decoder, utf8 = codecs.getincrementaldecoder("utf-8")(), utf8_check
    try:
        with path.open("rb") as file:
            while chunk := file.read(1 << 20):
                sha.update(chunk)
                window = tail + chunk
                seen = seen or b"/begin PROJECT" in window
                includes.update(m.decode("latin-1") for m in _INCLUDE.findall(window))
                tail = chunk[-300:]
                utf8 = utf8 and _decodes(decoder, chunk)
        utf8 = utf8 and _decodes(decoder, b"", final=True)
    except OSError as error:
        raise BadInputError(f"cannot read A2L {path}: {os_reason(error)}") from error
    return seen, includes, utf8


def _decodes(decoder: codecs.IncrementalDecoder, chunk: bytes, final: bool = False) -> bool:
    try:
        decoder.decode(chunk, final)
    except UnicodeDecodeError:
        return False
    return True


def open_a2l(path: Path, wanted: list[str] | None = None) -> tuple[sqlite3.Connection, dict[str, Any], Path, bool]:
    """(read-only database, the module's IF_DATA XCP, cache entry, partial) for ``path``, parsing it
    if needed. With ``wanted`` names, a large A2L not cached yet is read from a cut-out of it
    (``daq/a2l/scan.py``; partial = True) while the full parse runs in the background."""
    entry = cache_root() / f"{digest_a2l(path)}-v{FORMAT}-pya2ldb{version('pya2ldb')}"
    if (entry / "xcp.json").exists():
        _report_check(entry)
    elif wanted and path.stat().st_size > scan_bytes():
        scanned = _scanned(path, entry, wanted)
        if scanned is not None:
            xcp = json.loads((scanned / "xcp.json").read_text())
            db = sqlite3.connect(f"file:{scanned / 'a2l.a2ldb'}?mode=ro", uri=True, check_same_thread=False)
            return db, xcp, scanned, True
    if not (entry / "xcp.json").exists():
        try:
            entry.parent.mkdir(parents=True, exist_ok=True)
            _build(path, entry)
            _prune(entry.parent)
        except OSError as error:
            log.warning("no writable cache folder (%s): the A2L is parsed for this run only", error)
            entry = Path(tempfile.mkdtemp(prefix="coldphase-a2l-")) / "entry"
            _build(path, entry)
    with contextlib.suppress(OSError):
        os.utime(entry)  # most recently used: kept by _prune
    xcp = json.loads((entry / "xcp.json").read_text())
    db = sqlite3.connect(f"file:{entry / 'a2l.a2ldb'}?mode=ro", uri=True, check_same_thread=False)
    return db, xcp, entry, False


def scan_bytes() -> int:
    """A2Ls larger than this are cut out on a first start (``$COLDPHASE_A2L_SCAN_BYTES`` for tests)."""
    return int(os.environ.get("COLDPHASE_A2L_SCAN_BYTES", SCAN_BYTES))


def _scanned(path: Path, entry: Path, wanted: list[str]) -> Path | None:
    """A temporary entry parsed from the blocks ``wanted`` needs; the full parse started in the background.
    None when the scan cannot cut this file (it is then parsed whole, here)."""
    from daq.a2l.background import start_full_parse
    from daq.a2l.scan import ScanError, cut_a2l

    started = time.monotonic()
    try:
        text = cut_a2l(path.read_bytes(), wanted, path.parent)
    except (ScanError, OSError) as error:
        log.info("%s cannot be cut out (%s): parsed whole", path.name, error)
        return None
    folder = Path(tempfile.mkdtemp(prefix="coldphase-a2l-scan-"))
    (folder / path.name).write_bytes(text)
    try:
        _build(folder / path.name, folder / "entry", quiet=True)
    except BadInputError as error:  # the full parse decides, and names what is wrong
        log.info("the cut-out of %s is not readable (%s): parsed whole", path.name, error)
        shutil.rmtree(folder, ignore_errors=True)
        return None
    _say(f"read the {len(wanted)} variables of {path.name} from its blocks in {time.monotonic() - started:.1f} s; "
         f"the whole file is parsed in the background for the next start ({entry.parent})")
    try:
        start_full_parse(path, entry, folder, wanted)
    except OSError as error:  # no writable cache folder: every start reads the cut-out
        log.warning("no writable cache folder (%s): the full A2L is not parsed for the next start", error)
    return folder / "entry"


def _report_check(entry: Path) -> None:
    """One warning when the background parse found a cut-out read that differed from its own."""
    check = entry / CHECK_NAME
    if check.exists():
        mismatches = json.loads(check.read_text()).get("mismatches") or []
        if mismatches:
            _say(f"warning: an earlier first start read {', '.join(mismatches)} from a cut-out of the A2L "
                 f"differently than the full parse does now (see {check})")


def _build(path: Path, entry: Path, quiet: bool = False) -> None:
    """Parse with pya2l into a temporary folder beside ``entry``, then rename it into place."""
    size = path.stat().st_size
    say = _say if size > LOUD_BYTES and not quiet else log.info
    say(f"reading {path.name} ({size / 1e6:.1f} MB) with pya2ldb; cached for the next start in {entry.parent}")
    started = time.monotonic()
    work = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", dir=entry.parent))
    try:
        session = _import(path, work)
        from daq.a2l.ifdata import SEGMENTS_KEY, module_if_data, segment_if_data  # pya2l is loaded by now

        xcp = module_if_data(session)
        xcp[SEGMENTS_KEY] = segment_if_data(session)
        session.close()
        database = next(work.glob("*.a2ldb"))
        with contextlib.closing(sqlite3.connect(database)) as db:
            db.execute("PRAGMA journal_mode=DELETE")  # fold the WAL in: the entry is opened read-only
        database.rename(work / "a2l.a2ldb")
        (work / "xcp.json").write_text(json.dumps(xcp, default=str))
        try:
            work.rename(entry)
        except OSError:  # another recorder built it meanwhile
            if not (entry / "xcp.json").exists():
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    say(f"{path.name} read in {time.monotonic() - started:.1f} s")


def _say(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _import(path: Path, folder: Path) -> Any:
    # pya2l installs rich's traceback hook on import and logs to stdout through rich:
    # keep the process's hook and the recorder's stdout ours.
    hook = sys.excepthook
    try:
        import pya2l
    finally:
        sys.excepthook = hook
    encoding = a2l_encoding(path)
    unclosed = a2ml_unclosed(path.read_bytes().decode(encoding, errors="replace"))
    if unclosed is not None:  # pya2ldb's AML parser would never return
        raise BadInputError(f"{path}:{unclosed[0]}: damaged A2L: {unclosed[1]}")
    try:
        with captured_output() as log:  # also what pya2l prints through rich
            session = pya2l.import_a2l(str(path), progress_bar=False, loglevel="ERROR", output_dir=folder,
                                       encoding=encoding)
    except Exception as error:  # pya2l raises plain Exceptions ("cannot consume EOF") for what it cannot read
        logged = parse_error(log[0]) if log else None  # the syntax error it logged before it gave up names the line
        raise BadInputError(damaged(path, encoding, *(logged or (None, str(error))))) from error
    quiet_pya2l()
    syntax = parse_error(log[0])
    if syntax is not None:  # a syntax error: pya2l logged it and went on with a partial database
        session.close()
        raise BadInputError(damaged(path, encoding, *syntax))
    return session


def damaged(path: Path, encoding: str, line: int | None, message: str) -> str:
    """One line: the file, the line and what is wrong (the block structure's reason where it finds one)."""
    try:
        text = path.read_bytes().decode(encoding, errors="replace")
    except OSError:
        text = ""
    found = explain(text)
    if found is not None:
        return f"{path}:{found[0]}: damaged A2L: {found[1]}"
    message = re.sub(r"^\[\w+ \([\w.]+\)\]\s*", "", message.strip())  # pya2l's "[ERROR (pya2l.Preprocessor)]"
    named = re.search(r"include file '([^']+)'", message)  # an include that is not there: its line
    where = re.search(r'/include\s+"?' + re.escape(named.group(1)), text) if named else None
    if line is None and where:
        line = text.count("\n", 0, where.start()) + 1
    at = f"{path}:{line if line is not None else '?'}"
    unquoted = _unquoted_include(text, named.group(1)) if named else None
    if unquoted is not None:
        return f"{path}:{unquoted}"
    if named:  # not damaged: a file it includes (often the ECU's AML, shipped beside its A2L) is not there
        return f"{at}: the A2L includes {named.group(1)!r}, which is not in {path.parent}: put it beside the A2L"
    return f"{at}: damaged A2L: {message}"


def _unquoted_include(text: str, read: str) -> str | None:
    """"LINE: what is wrong" where pya2ldb (1.0.355) read an unquoted ``/include engine_ecu.a2l`` as ``read``:
    it drops the name's first and last characters, as if they were quotes."""
    for match in re.finditer(r'/include\s+([^"\s]+)', text):
        if match.group(1)[1:-1] == read:
            return (f"{text.count(chr(10), 0, match.start()) + 1}: pya2ldb reads the unquoted /include "
                    f'{match.group(1)} as {read!r}: write it /include "{match.group(1)}"')
    return None


def pya2l_session(database: Path) -> Any:
    """pya2l's own session on a cached database, for what only its API reads (CHARACTERISTICs with
    their record layouts and conversions); opening it costs pya2l's import, not a parse."""
    hook = sys.excepthook
    try:
        import pya2l
    finally:
        sys.excepthook = hook
    with contextlib.redirect_stdout(io.StringIO()):
        session = pya2l.open_existing(str(database), loglevel="ERROR")
    quiet_pya2l()
    return session


def _prune(root: Path) -> None:
    entries = sorted((p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")),
                     key=lambda p: p.stat().st_mtime, reverse=True)
    for old in entries[KEEP:]:
        shutil.rmtree(old, ignore_errors=True)
