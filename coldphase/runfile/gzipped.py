"""Gzipped CAN logs (``NAME.asc.gz``, ``NAME.log.gz``, ``NAME.trc.gz``), as labs archive them and as
python-can's ``LogReader`` opens them.

The log is decompressed into a temporary folder under its own name and read by its format's
module, so every check and note of that reader applies; errors and notes name the .gz file. A
gzip file cut short (a copy that stopped) keeps what it holds, marked incomplete.
"""

from __future__ import annotations

import gzip
import shutil
import tempfile
import zlib
from collections.abc import Callable
from pathlib import Path

from coldphase.errors import BadInputError, UserError
from coldphase.runfile.base import RunData, check_file

TEXT_LOGS = (".asc", ".log", ".trc")  # python-can's compressed logs are its text formats


def read(path: Path, read_plain: Callable[[Path], RunData]) -> RunData:
    inner = Path(path.name[: -len(".gz")])
    if inner.suffix.lower() not in TEXT_LOGS:
        raise BadInputError(f"{path}: a gzipped {inner.suffix or 'file'}; only gzipped CAN logs are read "
                            f"({', '.join(s + '.gz' for s in TEXT_LOGS)})")
    check_file(path)
    with tempfile.TemporaryDirectory(prefix="coldphase-gz-") as folder:
        plain = Path(folder) / inner.name
        cut = _decompress(path, plain)
        try:
            run = read_plain(plain)
        except UserError as error:
            raise type(error)(str(error).replace(str(plain), str(path))) from None
    run.notes = [note.replace(str(plain), str(path)) for note in run.notes]
    if cut:
        run.complete = False
        run.notes.append(f"{path.name} is cut short ({cut}): the log was read as far as it goes")
    return run


def _decompress(path: Path, plain: Path) -> str:
    """Writes the log out; returns why the gzip stream ended early, or "" when it is whole."""
    try:
        with gzip.open(path) as source, plain.open("wb") as target:
            try:
                shutil.copyfileobj(source, target)
            except (EOFError, zlib.error) as error:
                return str(error)
    except gzip.BadGzipFile as error:
        raise BadInputError(f"{path}: not a gzip file ({error})") from None
    except OSError as error:
        raise BadInputError(f"cannot read {path}: {error.strerror or error}") from None
    return ""
