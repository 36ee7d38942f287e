"""What every run-file format shares: the writer interface and the reader's result.

Like python-can's ``can/io/generic.py``: the recorder talks to one small ``RunWriter``
and never knows which format it fills; readers of all formats hand back one ``RunData``.
"""

from __future__ import annotations

import datetime as _dt
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from coldphase.tomlfile import TOMLDecodeError, loads as toml_loads
from coldphase.errors import BadInputError, os_reason
from coldphase.testsheet import JOURNAL_SUFFIX
from coldphase.records import FrameBatch, SignalBatch, XcpDaqBatch

# Attachment names (the same in every format, docs/file-format.md).
DBC_NAME = "vehicle.dbc"
A2L_NAME = "ecu.a2l"
TEST_NAME = "test.toml"

LIBRARY = f"coldphase {version('coldphase')}"  # names the writer inside each file


@dataclass
class RunData:
    """Everything a reader found in a run file.

    ``complete`` is False when the file was not closed or is damaged; ``notes`` then says
    what was recovered and what was lost, one sentence each.
    """

    frames: FrameBatch
    signals: dict[str, SignalBatch]  # raster -> samples
    events: list[dict[str, Any]]  # {"time_ns", "kind", "detail"}
    quality: dict[str, Any]  # the last quality record written
    metadata: dict[str, Any]  # "recorder": dict, "test_toml": str | None, "test": parsed TOML
    attachments: dict[str, bytes]
    xcp: XcpDaqBatch = field(default_factory=lambda: concat_xcp([]))  # raw DAQ packets, for traceability
    complete: bool = True
    notes: list[str] = field(default_factory=list)


def concat_xcp(batches: list[XcpDaqBatch]) -> XcpDaqBatch:
    """One batch of raw DAQ packets from many (empty when there are none)."""
    def join(name: str, dtype: str) -> np.ndarray:
        return np.concatenate([np.empty(0, dtype)] + [getattr(b, name) for b in batches]).astype(dtype)
    return XcpDaqBatch(join("timestamp_ns", "i8"), join("ecu_time_ns", "i8"), join("daq_list", "u2"),
                       join("length", "u2"), join("data", "u1"))


@dataclass
class Recovered:
    """What ``recover`` wrote: the closed file, and how much it holds."""

    path: Path
    frames: int
    samples: int  # signal values (samples x variables)
    already_closed: bool  # nothing to do: the file was complete
    notes: list[str]


def check_file(path: Path) -> None:
    """Missing, a directory, unreadable or empty: one line for the user, before any parser."""
    try:
        size = path.stat().st_size
        if path.is_dir():
            raise BadInputError(f"{path} is a directory, not a run file")
        with open(path, "rb"):
            pass
    except FileNotFoundError as error:
        raise BadInputError(f"{path}: no such file") from error
    except OSError as error:
        raise BadInputError(f"cannot read {path}: {os_reason(error)}") from error
    if size == 0:
        raise BadInputError(f"{path} is empty")
    if size < LFS_POINTER_MAX:
        _refuse_lfs_pointer(path)


LFS_POINTER = b"version https://git-lfs.github.com/spec/"  # Git LFS's pointer file, in place of the file
LFS_POINTER_MAX = 1024  # a pointer is three short lines


def _refuse_lfs_pointer(path: Path) -> None:
    """A clone without git-lfs holds a three-line pointer where the log or MDF file should be; every
    format's parser would call it damaged, so it is named for what it is, with the real file's size."""
    with open(path, "rb") as file:
        head = file.read(LFS_POINTER_MAX)
    if head.startswith(LFS_POINTER):
        size = next((line.split()[1] for line in head.decode(errors="replace").splitlines()
                     if line.startswith("size ") and len(line.split()) == 2), "?")
        raise BadInputError(f"{path}: a Git LFS pointer to a file of {size} bytes, not the file itself: "
                            "fetch it with 'git lfs pull' in its clone")


def dbc_text(dbc: str | Path | None) -> str | None:
    """A ``Path`` is read from disk; a ``str`` is the DBC text itself."""
    if isinstance(dbc, Path):
        try:
            return dbc.read_text()
        except OSError as error:
            raise BadInputError(f"cannot read DBC {dbc}: {os_reason(error)}") from error
    return dbc


def recorder_info(recorder: dict[str, Any] | None) -> dict[str, str]:
    """Recorder info as MCAP metadata wants it (str -> str), stamped with its creation time."""
    info = {str(k): str(v) for k, v in (recorder or {}).items()}
    info.setdefault("created", _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"))
    return info


def parse_test_toml(text: str | None, origin: str) -> dict[str, Any]:
    """The test metadata as a dict; a file that is not TOML is the user's to fix."""
    if text is None:
        return {}
    try:
        return toml_loads(text)
    except TOMLDecodeError as error:
        raise BadInputError(f"{origin}: not valid TOML: {error}") from error


@dataclass(frozen=True)
class Flushing:
    """How often a writer puts what it was handed on disk, and whether it waits for the disk to have it
    (``daq record``: a power cut loses at most the last second)."""

    fsync: bool = False
    every_s: float = 1.0


class RunWriter(ABC):
    """One open run file. Data handed to it reaches the disk at every ``flush()``, and at
    least once a second while writes keep coming; ``close()`` leaves a complete file.

    Constructed with the DBC (``Path`` or text), the test metadata TOML text (or None),
    the recorder info (name, version, command, ...) and the A2L text when XCP is used.
    """

    def __init__(self, path: Path, *, dbc: str | Path | None = None, test_toml: str | None = None,
                 recorder: dict[str, Any] | None = None, a2l: str | None = None,
                 flushing: Flushing = Flushing()) -> None:
        self.path = Path(path)
        self.dbc = dbc_text(dbc)
        self.test_toml = test_toml
        self.recorder = recorder_info(recorder)
        self.a2l = a2l
        self.fsync = flushing.fsync
        self.flush_interval_s = flushing.every_s

    @abstractmethod
    def write_frames(self, batch: FrameBatch) -> None: ...

    @abstractmethod
    def write_signals(self, batch: SignalBatch) -> None: ...

    @abstractmethod
    def write_xcp(self, batch: XcpDaqBatch) -> None:
        """Raw DAQ packets as received, beside the physical values decoded from them."""

    @abstractmethod
    def write_event(self, time_ns: int, kind: str, detail: str) -> None: ...

    @abstractmethod
    def write_quality(self, quality: dict[str, Any]) -> None: ...

    @abstractmethod
    def flush(self) -> None: ...

    @abstractmethod
    def close(self) -> None: ...

    @property
    def recording_path(self) -> Path:
        """The file the data reaches while recording (what grows on disk): the run file itself, unless
        the format keeps a journal beside it until ``close()``."""
        return self.path

    def discard(self) -> None:
        """Remove what this writer left, once closed: a start that recorded nothing (an XCP slave that
        never answered) leaves neither a run file nor a journal."""
        for path in {self.path, self.recording_path}:
            path.unlink(missing_ok=True)

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 tb: TracebackType | None) -> None:
        # Close on any way out, Ctrl-C included: closing is what keeps the data.
        self.close()


def journal_path(path: Path) -> Path:
    """The journal a writer keeps beside ``path`` while recording (``NAME.mf4.journal.mcap``); a killed
    recorder leaves it, and ``daq recover`` rebuilds the run file from it."""
    return path.with_name(path.name + JOURNAL_SUFFIX)
