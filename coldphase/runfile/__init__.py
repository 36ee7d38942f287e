"""Run files: pick the format module from the suffix (like python-can's ``can.Logger``).

Each format module (``mcap_format``, ``mf4_format``) holds its writer class, ``read``
and ``recover`` side by side; adding a format is one module and one table entry. The
labs' CAN logs (BLF, ASC, TRC, candump) are read only, through python-can's readers
(``canlog`` and a module per format): they have no writer here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from coldphase.errors import BadInputError
from coldphase.testsheet import JOURNAL_SUFFIX, sidecar_path
from coldphase.runfile.gzipped import TEXT_LOGS
from coldphase.runfile.base import Flushing, Recovered, RunData, RunWriter, parse_test_toml

# Suffix -> (module, writer class or None: read only). Modules load on first use: importing
# asammdf alone takes ~0.45 s, which every ``daq`` command would pay otherwise.
FORMATS: dict[str, tuple[str, str | None]] = {
    ".mcap": ("coldphase.runfile.mcap_format", "McapRunWriter"),
    ".mf4": ("coldphase.runfile.mf4_format", "Mf4RunWriter"),
    ".mdf": ("coldphase.runfile.mf4_format", "Mf4RunWriter"),
    ".blf": ("coldphase.runfile.blf_format", None),
    ".asc": ("coldphase.runfile.asc_format", None),
    ".trc": ("coldphase.runfile.trc_format", None),
    ".log": ("coldphase.runfile.candump_format", None),  # candump -l, as python-can's LogReader takes .log
}
CAN_LOGS = tuple(suffix for suffix, (_, writer) in FORMATS.items() if writer is None)
# A CANedge logger writes these when its compression or encryption is on: MF4 inside, not readable as MF4.
CANEDGE_PACKED = {".mfc": "compressed", ".mfe": "encrypted", ".mfm": "encrypted"}

# What a folder of split files is searched for: every format, the text logs gzipped, and what a CANedge packs
# (refused by name rather than passed over: the recording would have a hole).
RUN_FILE_ENDINGS = (*FORMATS, *(suffix + ".gz" for suffix in TEXT_LOGS), *CANEDGE_PACKED)

__all__ = ["Flushing", "RunData", "RunWriter", "Recovered", "RUN_FILE_ENDINGS", "open_writer", "read_run",
           "recover_run", "sidecar_path", "sheet_of_run"]


def _is_journal(path: Path) -> bool:
    return path.name.lower().endswith((".mf4" + JOURNAL_SUFFIX, ".mdf" + JOURNAL_SUFFIX))


def _format(path: Path) -> tuple[ModuleType, type[RunWriter] | None]:
    suffix = ".mf4" if _is_journal(path) else path.suffix.lower()
    if suffix in CANEDGE_PACKED:
        raise BadInputError(f"{path}: a CANedge log file {CANEDGE_PACKED[suffix]} by the logger; convert it to a "
                            "plain .MF4 with CSS Electronics' MF4 converters (mdf2finalized) and read that")
    if suffix not in FORMATS:
        raise BadInputError(f"{path}: unknown run-file type {path.suffix or '(no suffix)'!r}; expected .mcap or "
                            f".mf4 (or a CAN log: {', '.join(CAN_LOGS)}, the text ones also gzipped)")
    module_name, writer = FORMATS[suffix]
    module = importlib.import_module(module_name)
    return module, None if writer is None else getattr(module, writer)


def open_writer(path: str | Path, **kw: Any) -> RunWriter:
    """A writer for ``path``'s format; ``kw`` as ``RunWriter`` takes them."""
    path = Path(path)
    writer = _format(path)[1]
    if writer is None:
        raise BadInputError(f"{path}: {path.suffix} logs are read, not written: record into .mcap or .mf4")
    return writer(path, **kw)


def read_run(path: str | Path, progress: Callable[[str, float], None] | None = None) -> RunData:
    """Everything in a run file; damaged or unclosed files come back with ``complete`` False.

    The sidecar ``NAME.test.toml``, when present, wins over the embedded test metadata:
    the lab's bag results are usually added after the run. ``progress(what, fraction)`` hears of each file
    of a folder as it is read.
    """
    path = Path(path)
    if path.is_dir():
        from coldphase.runfile import folder

        run = folder.read_folder(path, RUN_FILE_ENDINGS, _read_file, progress)
    else:
        run = _read_file(path)
    sidecar = sheet_of_run(path)
    if sidecar is not None:
        try:
            text = sidecar.read_text()
        except (OSError, UnicodeDecodeError) as error:
            raise BadInputError(f"cannot read {sidecar}: {error}") from error
        run.metadata["test"] = parse_test_toml(text, str(sidecar))
        if run.metadata.get("test_toml") not in (None, text):
            run.notes.append(f"test metadata taken from {sidecar.name}, which differs from the embedded copy")
        run.metadata["test_toml"] = text
    return run


def sheet_of_run(path: str | Path) -> Path | None:
    """Where a run's bag results are: ``NAME.test.toml`` beside the run file (or beside a folder of split
    files, else the one inside it); None when there is none."""
    path = Path(path)
    if path.is_dir():
        from coldphase.runfile import folder

        return folder.sheet_of_folder(path)
    sidecar = sidecar_path(path)
    return sidecar if sidecar.is_file() else None


def _read_file(path: Path) -> RunData:
    return _read_gzipped(path) if path.suffix.lower() == ".gz" else _read_plain(path)


def _read_plain(path: Path) -> RunData:
    module, _ = _format(path)
    if _is_journal(path):
        return importlib.import_module("coldphase.runfile.mcap_format").read(path)
    return module.read(path)


def _read_gzipped(path: Path) -> RunData:
    from coldphase.runfile import gzipped

    return gzipped.read(path, _read_plain)


def recover_run(path: str | Path, out: str | Path | None = None) -> Recovered:
    """Rebuild a closed run file from an unclosed one (or from an .mf4's journal)."""
    path = Path(path)
    if path.is_dir():
        raise BadInputError(f"{path} is a folder: daq recover rebuilds one run file at a time")
    module, _ = _format(path)
    if out is not None and _format(Path(out))[0] is not module:
        raise BadInputError(f"--out {out} must have the same format as {path}")
    return module.recover(path, Path(out) if out is not None else None)
