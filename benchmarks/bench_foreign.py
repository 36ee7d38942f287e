"""Every file other tools wrote (``../shared/data/foreign``), read by coldphase and by the reference.

CAN logs (BLF, ASC, TRC, candump) and MF4 bus logging: frame by frame against python-can's own
readers (id, extended/remote/error/FD flags, channel, payload, time to 1 us). MDF files: every
numeric channel against asammdf's ``MDF.get()`` physical values (value-to-text channels as their
texts). One table row per file: what it is, how much matched, or the project's one-line refusal,
and a verdict; a summary line. The reference is python-can and asammdf, as the issue asks: a file
python-can reads that coldphase refuses is flagged, one coldphase reads differently is DIFFERS. A log
holding another format than its suffix says (a CANoe ASC saved as ``Log1.log``), which coldphase reads
by what it holds and says so in its first note, is compared with python-can's reader of that format.

    python benchmarks/bench_foreign.py [FOLDER] [--kinds can|mdf|all]

FOLDER: ``$COLDPHASE_SHARED/data/foreign``, else ``<repo>/../shared/data/foreign``. Exit code 0.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any


from coldphase.errors import UserError

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' comparison with asammdf
from tests.foreign_files.reference import channels_against_asammdf  # noqa: E402
from coldphase.records import FLAG_ERROR, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FrameBatch
from coldphase.runfile import read_run

ROOT = Path(__file__).resolve().parents[1]
ENV = "COLDPHASE_SHARED"  # the shared test inputs when they are not beside the clone (a git worktree)
CAN_SUFFIXES = (".blf", ".asc", ".trc", ".log")
MDF_SUFFIXES = (".mf4", ".mdf")
SKIP = {"README.md", "MANIFEST.tsv"}
FLAGS = (FLAG_EXTENDED, FLAG_REMOTE, FLAG_ERROR, FLAG_FD)  # the flags compared (python-can's is_rx differs by tool)
_DIGITS = re.compile(r"(\d+)$")
HELD_AS = re.compile(r"^\S+ holds .*: read as (ASC|TRC)$")  # the reader's note on a log under another suffix


@dataclass
class Row:
    """One file's comparison: ``equal`` of ``total`` frames or channels, or why it was not compared."""

    path: str
    kind: str
    equal: int = 0
    total: int = 0
    refused: str = ""  # the project's one-line refusal
    reference: str = ""  # the reference reader's failure, when it has one
    extra: str = ""  # what coldphase reads that the reference does not (error frames python-can drops)
    unmatched: int = 0  # frames coldphase reads that python-can does not, error frames apart
    first_difference: str = ""
    incomplete: bool = False  # the project marks the file incomplete (a note says what is missing)

    @property
    def verdict(self) -> str:
        if self.refused:
            return "refused, python-can reads frames" if self.total else "refused"
        if self.reference and not self.total:
            return "read (reference refuses)"
        if self.reference and self.equal == self.total and not self.unmatched:
            return "ok (python-can stops early)"
        return "ok" if self.equal == self.total and not self.unmatched else "DIFFERS"

    def result(self) -> str:
        if self.refused:
            return f"refused: {self.refused}"
        unit = "channels" if self.kind == "MDF" else "frames"
        text = f"{self.equal}/{self.total} {unit} equal" + (f", {self.unmatched} more" if self.unmatched else "")
        text += (f" (+{self.extra})" if self.extra else "") + (", incomplete (noted)" if self.incomplete else "")
        return text + (f"; {self.reference}" if self.reference else "")


def data_dir() -> Path:
    """``$COLDPHASE_SHARED/data/foreign``, else ``<repo>/../shared/data/foreign``."""
    return Path(os.environ.get(ENV) or ROOT.parent / "shared") / "data" / "foreign"


def log_suffix(path: Path) -> str:
    """``.asc`` for ``x.asc`` and for a gzipped ``x.asc.gz`` (python-can opens both)."""
    suffixes = [s.lower() for s in path.suffixes]
    return suffixes[-2] if len(suffixes) > 1 and suffixes[-1] == ".gz" else path.suffix.lower()


def kind_of(path: Path) -> str:
    suffix = log_suffix(path)
    if suffix in CAN_SUFFIXES:
        return (suffix[1:].upper() if suffix != ".log" else "candump") + (" gz" if path.suffix.lower() == ".gz" else "")
    return "MDF" if suffix in MDF_SUFFIXES else (suffix[1:] or "file")


def files(folder: Path, kinds: str) -> list[Path]:
    found = sorted(p for p in folder.rglob("*") if p.is_file() and p.name not in SKIP and p.suffix.lower() != ".dbc")
    if kinds == "can":
        return [p for p in found if log_suffix(p) in CAN_SUFFIXES]
    if kinds == "mdf":
        return [p for p in found if p.suffix.lower() in MDF_SUFFIXES]
    return found


# ---- the reference: python-can's readers ------------------------------------------------------

def _reader(path: Path, suffix: str) -> Any:
    import gzip

    import can

    source: Any = gzip.open(path, "rt") if path.suffix.lower() == ".gz" else path
    if suffix == ".asc":  # absolute times, as coldphase reads them (the log's start line + each offset)
        return can.ASCReader(source, relative_timestamp=False)
    return {".blf": can.BLFReader, ".trc": can.TRCReader, ".log": can.CanutilsLogReader,
            ".mf4": can.MF4Reader}[suffix](source)


def reference_messages(path: Path, suffix: str | None = None) -> tuple[list[Any], str]:
    """python-can's messages (in time order, as coldphase keeps them) and its failure, if any; ``suffix``:
    the reader of the format the file holds, where that is not its suffix's (an ASC saved as ``.log``)."""
    messages: list[Any] = []
    why = ""
    try:
        reader = _reader(path, suffix or log_suffix(path))
        try:
            messages.extend(reader)
        finally:
            reader.stop()
    except Exception as error:  # noqa: BLE001 - the reference's own failure is a result, not a crash
        why = f"python-can: {type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"[:100]
    order = sorted(range(len(messages)), key=lambda k: round(messages[k].timestamp * 1e9))
    return [messages[k] for k in order], why


def _channel(value: Any) -> int:
    """python-can's channel as a number: an int, or the digits ending an interface name ("can0")."""
    if isinstance(value, int):
        return value & 0xFF
    match = _DIGITS.search(str(value or ""))
    return int(match.group(1)) & 0xFF if match else 0


def _message_key(m: Any, cut: bool) -> tuple:
    """python-can's message as coldphase keeps a frame; ``cut``: a payload longer than its frame type
    holds (a classic frame 8 bytes, FD 64) compared by the bytes it holds, as coldphase notes it."""
    flags = (FLAG_EXTENDED * m.is_extended_id | FLAG_REMOTE * m.is_remote_frame | FLAG_ERROR * m.is_error_frame
             | FLAG_FD * m.is_fd)
    data = b"" if m.is_remote_frame else bytes(m.data or b"")
    return (m.arbitration_id & 0x1FFFFFFF, flags, _channel(m.channel), data[:64 if m.is_fd else 8] if cut else data,
            round(m.timestamp * 1e6))


def _frame_keys(frames: FrameBatch) -> list[tuple]:
    lengths = frames.lengths()
    mask = sum(FLAGS)
    return [(int(frames.arbitration_id[k]), int(frames.flags[k]) & mask, int(frames.channel[k]),
             bytes(frames.data[k, :lengths[k]]), round(int(frames.timestamp_ns[k]) / 1e3))
            for k in range(len(frames))]


def compare_frames(row: Row, run: Any, messages: list[Any]) -> None:
    """Frame by frame, each of python-can's frames matched to one of coldphase's (a multiset: ties in
    time may be ordered differently). Frames coldphase reads beyond python-can's are counted apart
    where its notes say why (error frames python-can drops, frames python-can skips), and frames after
    the line python-can stopped at (its failure in ``row.reference``); any other is a difference."""
    noted_cut = any("more payload than" in note for note in run.notes)
    ours, theirs = Counter(_frame_keys(run.frames)), Counter(_message_key(m, noted_cut) for m in messages)
    row.total = sum(theirs.values())
    row.equal = sum((ours & theirs).values())
    cut = sum(1 for m in messages if len(m.data or b"") > (64 if m.is_fd else 8)) if noted_cut else 0
    beyond = ours - theirs
    last = max((key[4] for key in theirs), default=None) if row.reference else None
    skips = any("python-can's reader skips" in note for note in run.notes)  # frames it skips, and says so
    read_apart = any("error frames read from" in note for note in run.notes)  # the reader says it reads them
    errors = sum(n for key, n in beyond.items() if key[1] & FLAG_ERROR) if read_apart and not skips else 0
    after = sum(n for key, n in beyond.items() if not key[1] & FLAG_ERROR and last is not None and key[4] > last)
    skipped = sum(beyond.values()) - errors - after if skips else 0
    row.extra = ", ".join(text for n, text in ((errors, f"{errors} error frames python-can drops"),
                                                (after, f"{after} frames after python-can's failure"),
                                                (skipped, f"{skipped} frames python-can skips, noted"),
                                                (cut, f"{cut} payloads cut to the frame's size, noted")) if n)
    row.unmatched = sum(beyond.values()) - errors - after - skipped
    if row.equal != row.total or row.unmatched:
        missing = next(iter(theirs - ours), "-")
        surplus = next((k for k in beyond if not k[1] & FLAG_ERROR), "-")
        row.first_difference = (f"{sum(ours.values())} frames against {row.total}; python-can's {missing} "
                                f"not read; coldphase's {surplus} not python-can's")


# ---- MDF channels: asammdf's physical values ----------------------------------------------------

def compare_channels(row: Row, run: Any, path: Path) -> None:
    """The tests' own comparison (tests/foreign_files/reference.py), so the table and the tests
    can never disagree on what "equal to asammdf" means."""
    count = channels_against_asammdf(path, run)
    row.total, row.equal = count.numeric + count.text, count.numeric_equal + count.text_equal
    row.first_difference = count.wrong[0] if count.wrong else ""


# ---- one file, the table ----------------------------------------------------------------------

def compare_file(path: Path, folder: Path) -> list[Row]:
    """The rows of one file: frames (CAN logs, MF4 bus logging), channels (MDF)."""
    name, kind = str(path.relative_to(folder)), kind_of(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = read_run(path)
    except UserError as error:
        row = Row(name, kind, refused=str(error).replace(str(path), path.name))
        if kind != "MDF" and log_suffix(path) in CAN_SUFFIXES:
            row.total = len(reference_messages(path)[0])
        return [row]
    rows = []
    if kind != "MDF" or len(run.frames):
        held = next((m[1] for note in run.notes[:1] if (m := HELD_AS.search(note))), None)
        row = Row(name, "MF4 bus" if kind == "MDF" else (f"{held} {path.suffix.lower()}" if held else kind))
        suffix = f".{held.lower()}" if held else None
        messages, row.reference = reference_messages(path, suffix) if path.suffix.lower() != ".mdf" else ([], "")
        compare_frames(row, run, messages)
        row.incomplete = not run.complete
        rows.append(row)
    if kind == "MDF":
        row = Row(name, kind)
        try:
            compare_channels(row, run, path)
        except Exception as error:  # noqa: BLE001 - asammdf's own failure is a result, not a crash
            row.reference = f"asammdf: {type(error).__name__}: {error}"[:100]
        if row.total or not rows:
            rows.append(row)
    return rows


def print_table(rows: list[Row], verbose: bool) -> None:
    width = max([len(r.path) for r in rows] + [4])
    print(f"{'file':<{width}}  {'kind':<8} {'verdict':<32} result")
    for r in rows:
        print(f"{r.path:<{width}}  {r.kind:<8} {r.verdict:<32} {r.result()}")
        if verbose and r.first_difference:
            print(f"{'':<{width}}  {'':<8} {'':<32} {r.first_difference}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", type=Path, default=None)
    parser.add_argument("--kinds", choices=("can", "mdf", "all"), default="all")
    parser.add_argument("--verbose", action="store_true", help="the first difference of each file that differs")
    args = parser.parse_args(argv)
    folder = args.folder or data_dir()
    if not folder.is_dir():
        print(f"bench_foreign: no folder {folder} (give one, or set {ENV})", file=sys.stderr)
        return 0
    start = time.perf_counter()
    rows = [row for path in files(folder, args.kinds) for row in compare_file(path, folder)]
    print_table(rows, args.verbose)
    verdicts: dict[str, int] = {}
    for r in rows:
        verdicts[r.verdict] = verdicts.get(r.verdict, 0) + 1
    counts = ", ".join(f"{v} {k}" for k, v in sorted(verdicts.items()))
    print(f"{len(rows)} rows from {len(files(folder, args.kinds))} files in {folder}: {counts} "
          f"({time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
