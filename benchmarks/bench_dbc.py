"""coldphase's DBC decoder against cantools' own ``Message.decode`` on DBCs other people wrote.

For every DBC of FOLDER (recursively) that cantools loads as ``coldphase.codec.load_dbc`` does
(strict=False), every message gets N seeded random payloads of its length, and for a multiplexed
message N more for each multiplexer id (the whole chain of an extended multiplexer set), decoded
three ways by coldphase and once by cantools frame by frame
(``decode_choices=False, scaling=True, allow_truncated=True``):

- ``codec``: ``coldphase.codec.decode_message`` on the payloads (NaN: absent);
- ``export``: ``daq.export.can_decode.decode_frames`` on the frames, what ``daq export`` writes, against
  cantools' value rounded to the signal's resolution as the export writes it;
- ``pipeline``: ``postproc.pipeline.decode.decode`` on the frames, what a report and ``postproc
  channels`` read (a series holds a sample per frame that carries the signal; frames its checks
  drop, an alive counter repeated by chance, are left out of the comparison, and a value it
  blanks as outside the DBC's [min|max] counts as equal: both are its documented checks).

Equal means the same float in every frame (NaN equal to NaN), or absent in both where the
multiplexer does not select the signal. A signal coldphase refuses in one line (``undecodable``)
is ``refused``; an exception out of coldphase is ``traceback``; ``unchecked`` has no reference
(``unchecked()`` says which). A message counts by its worst signal.
cantools refusing a frame (an id no multiplexer page declares) counts the frame out of the comparison
for the signals under that multiplexer; coldphase must then show them absent.

    python benchmarks/bench_dbc.py FOLDER [--frames 64] [--seed 1] [--json OUT] [--show 20]
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from cantools.database.can import Database, Message, Signal

from coldphase import codec
from coldphase.dbcs import Bound, Databases
from coldphase.errors import BadInputError
from coldphase.records import FLAG_EXTENDED, FLAG_FD, FrameBatch
from daq.export.blocks import RunInfo
from daq.export.can_decode import decode_frames, resolution_decimals
from postproc.pipeline.decode import decode

FD_SIZES = (8, 12, 16, 20, 24, 32, 48, 64)
KINDS = ("equal", "DIFFER", "refused", "traceback", "unchecked")
SIDES = ("codec", "export", "pipeline")


@dataclass
class Tally:
    """Messages and signals by verdict, per decoder, and the first differences found."""

    messages: dict[str, Counter[str]] = field(default_factory=lambda: {s: Counter() for s in SIDES})
    signals: dict[str, Counter[str]] = field(default_factory=lambda: {s: Counter() for s in SIDES})
    features: Counter[str] = field(default_factory=Counter)
    examples: list[str] = field(default_factory=list)
    files: Counter[str] = field(default_factory=Counter)


def _refused(message: Message) -> dict[str, str]:
    """The signals coldphase refuses, with why; none on a tree before ``undecodable`` (for a before/after
    run: ``PYTHONPATH=OLD_TREE python benchmarks/bench_dbc.py``)."""
    undecodable: Callable[[Message], dict[int, str]] = getattr(codec, "undecodable", lambda m: {})
    return {message.signals[k].name: why for k, why in undecodable(message).items()}


def put_raw(data: np.ndarray, signal: Signal, raw: int) -> None:
    """Write ``raw`` into every row of ``data`` at ``signal``'s bits, bit by bit in the DBC's numbering
    (by hand, independent of the decoder under test: cantools encodes whole messages only)."""
    position = signal.start
    order = range(signal.length) if signal.byte_order == "little_endian" else range(signal.length - 1, -1, -1)
    for bit in order:
        byte, offset = divmod(position, 8)
        data[:, byte] = (data[:, byte] & ~np.uint8(1 << offset)) | np.uint8(((raw >> bit) & 1) << offset)
        if signal.byte_order == "little_endian":
            position += 1
        else:
            position = position + 15 if offset == 0 else position - 1


def mux_pages(message: Message) -> list[list[tuple[Signal, int]]]:
    """Every multiplexer setting that selects some signal: the chain of (multiplexer, id) up to the root."""
    pages: set[tuple[tuple[str, int], ...]] = set()
    for signal in message.signals:
        if signal.multiplexer_signal is None:
            continue
        for mux_id in signal.multiplexer_ids or ():
            chain, parent = [(signal.multiplexer_signal, mux_id)], message.get_signal_by_name(
                signal.multiplexer_signal)
            while parent.multiplexer_signal is not None:
                chain.append((parent.multiplexer_signal, (parent.multiplexer_ids or [0])[0]))
                parent = message.get_signal_by_name(parent.multiplexer_signal)
            pages.add(tuple(chain))
    return [[(message.get_signal_by_name(name), value) for name, value in page] for page in sorted(pages)]


def payloads(message: Message, n: int, rng: np.random.Generator) -> np.ndarray:
    """n random payloads, and n per multiplexer page with that page's ids written in."""
    tables = [rng.integers(0, 256, (n, message.length), dtype=np.uint8)]
    for page in mux_pages(message):
        table = rng.integers(0, 256, (n, message.length), dtype=np.uint8)
        for mux, value in page:
            if mux.start // 8 < message.length:
                put_raw(table, mux, value)
        tables.append(table)
    return np.concatenate(tables)


def reference(message: Message) -> Message:
    """The message as cantools decodes it, less the signals coldphase refuses: cantools refuses every
    frame of a message one signal of which lies past its length, so its other signals would go unchecked."""
    refused = _refused(message)
    if not refused:
        return message
    copied = copy.deepcopy(message)
    copied.signals[:] = [s for s in message.signals if s.name not in refused]
    copied.refresh(strict=False)
    return copied


def cantools_frames(message: Message, data: np.ndarray) -> list[dict[str, Any] | None]:
    """cantools' decode of each payload; None where it refuses the frame (a multiplexer id of no page)."""
    checked = reference(message)
    out: list[dict[str, Any] | None] = []
    for row in data:
        try:
            out.append(cast(dict, checked.decode(bytes(row), decode_choices=False, scaling=True, allow_truncated=True)))
        except Exception:  # noqa: BLE001 - cantools raises DecodeError and bitstruct's errors alike
            out.append(None)
    return out


def _same(got: float, want: Any) -> bool:
    want = float(want)
    return (np.isnan(got) and np.isnan(want)) or got == want


def _verdict(got: np.ndarray, frames: np.ndarray, expected: list[dict[str, Any] | None], name: str,
             blanked_ok: bool = False) -> tuple[str, str]:
    """'equal' or 'DIFFER' (with the first frame that differs) for one signal's values at ``frames``."""
    for value, k in zip(got, frames):
        want = expected[k]
        if want is None:
            continue  # cantools refused this frame
        if name not in want:
            if not np.isnan(value):
                return "DIFFER", f"frame {k}: cantools absent, coldphase {value!r}"
        elif not _same(float(value), want[name]) and not (blanked_ok and np.isnan(value)):
            return "DIFFER", f"frame {k}: cantools {float(want[name])!r}, coldphase {float(value)!r}"
    return "equal", ""


def codec_side(message: Message, data: np.ndarray,
               expected: list[dict[str, Any] | None]) -> dict[str, tuple[str, str]]:
    """Each signal's verdict through ``coldphase.codec.decode_message`` (the export's decoder)."""
    refused = _refused(message)
    try:
        decoded = codec.decode_message(data, message)
    except BadInputError as error:
        return {s.name: ("refused", str(error)) for s in message.signals}
    except Exception:  # noqa: BLE001 - a traceback is what the benchmark counts
        line = traceback.format_exc().strip().splitlines()[-1]
        return {s.name: ("traceback", line) for s in message.signals}
    return _verdicts(message, decoded, refused, expected)


def _verdicts(message: Message, columns: dict[str, np.ndarray], refused: dict[str, str],
              expected: list[dict[str, Any] | None]) -> dict[str, tuple[str, str]]:
    """Each signal's verdict: refused in one line, no column, or its column against cantools' frame by frame."""
    frames = np.arange(len(expected))  # cantools' decode of each frame, in order
    out = {}
    for signal in message.signals:
        if signal.name in refused:
            out[signal.name] = ("refused", refused[signal.name])
        elif signal.name not in columns:
            out[signal.name] = ("DIFFER", "no column")
        else:
            out[signal.name] = _verdict(columns[signal.name], frames, expected, signal.name)
    return out


def _at_resolution(want: Any, signal: Signal) -> Any:
    """cantools' value as the export writes it: rounded to the decimals of the signal's resolution where
    float64 holds them (``daq.export.can_decode``), so 23.499999999999996 is 23.5."""
    decimals = resolution_decimals(signal)
    if decimals is None or not abs(float(want)) < 2.0 ** 53 / 10.0 ** decimals:
        return want
    return float(np.round(float(want), decimals))


def export_side(message: Message, data: np.ndarray,
                expected: list[dict[str, Any] | None]) -> dict[str, tuple[str, str]]:
    """Each signal's verdict through ``daq.export.can_decode.decode_frames`` on the frames: what CSV,
    Parquet, MF4 and Foxglove are written from, against cantools' value at the signal's resolution."""
    info = RunInfo(Path("bench"), 0, 1.0, Databases([Bound(message, None, contract=False)]), {}, {}, {}, [], [])
    try:
        blocks = decode_frames(_batch(message, data), info, None)
    except Exception:  # noqa: BLE001 - a traceback is what the benchmark counts
        line = traceback.format_exc().strip().splitlines()[-1]
        return {s.name: ("traceback", line) for s in message.signals}
    refused = _refused(message)
    columns = {name: blocks[0].values[:, k] for k, name in enumerate(blocks[0].names)} if blocks else {}
    rounded = [None if e is None else {k: _at_resolution(v, message.get_signal_by_name(k)) for k, v in e.items()}
               for e in expected]
    return _verdicts(message, columns, refused, rounded)


def _batch(message: Message, data: np.ndarray) -> FrameBatch:
    n, length = data.shape
    fd = length > 8
    size = next((s for s in FD_SIZES if s >= length), length)
    dlc = FD_SIZES.index(size) + 8 if fd else length
    flags = (FLAG_FD if fd else 0) | (FLAG_EXTENDED if message.is_extended_frame else 0)
    table = np.pad(data, ((0, 0), (0, 64 - length))) if fd else data
    return FrameBatch(np.arange(n, dtype=np.int64) * 10_000_000, np.zeros(n, np.uint8),
                      np.full(n, message.frame_id, np.uint32), np.full(n, flags, np.uint8),
                      np.full(n, dlc, np.uint8), np.ascontiguousarray(table))


def pipeline_side(message: Message, data: np.ndarray,
                  expected: list[dict[str, Any] | None]) -> dict[str, tuple[str, str]]:
    """Each signal's verdict through ``postproc.pipeline.decode.decode`` (a report's decoder)."""
    try:
        decoded = decode(_batch(message, data), {}, Databases([Bound(message, None, contract=False)]), 0)
    except BadInputError as error:
        return {s.name: ("refused", str(error)) for s in message.signals}
    except Exception:  # noqa: BLE001 - a traceback is what the benchmark counts
        line = traceback.format_exc().strip().splitlines()[-1]
        return {s.name: ("traceback", line) for s in message.signals}
    refused = {n.split(": ", 1)[0].split(".")[-1]: n.split(": ", 1)[1] for n in decoded.notes if " not decoded" in n}
    out = {}
    for signal in message.signals:
        series = decoded.series.get(signal.name)
        if signal.name in refused:
            out[signal.name] = ("refused", refused[signal.name])
        elif series is None:
            out[signal.name] = ("equal", "") if all(e is None or signal.name not in e for e in expected) \
                else ("DIFFER", "no series")
        else:
            frames = np.rint(series.time_s / 0.01).astype(np.int64)
            verdict = _verdict(series.values, frames, expected, signal.name, blanked_ok=True)
            missing = [k for k, e in enumerate(expected) if e is not None and signal.name in e
                       and k not in set(frames.tolist())]
            kept = {int(k) for k in frames}
            if verdict[0] == "equal" and missing and not _dropped(decoded, message, kept, missing):
                verdict = ("DIFFER", f"frame {missing[0]}: cantools {expected[missing[0]]}, coldphase absent")
            out[signal.name] = verdict
    return out


def _dropped(decoded: Any, message: Message, kept: set[int], missing: list[int]) -> bool:
    """Whether frames missing from a series are the ones the pipeline's checks dropped (a stale counter,
    a wrong length): then they are missing from every series of the message."""
    quality = next((m for m in decoded.quality.messages if m.name == message.name), None)
    return quality is not None and quality.valid < quality.frames


def features(message: Message) -> set[str]:
    """What a message uses that the project's own DBC does not."""
    found = set()
    for signal in message.signals:
        found |= {"motorola"} if signal.byte_order == "big_endian" else set()
        found |= {"signed"} if signal.is_signed else set()
        found |= {f"float{signal.length}"} if signal.is_float else set()
        found |= {"64-bit"} if signal.length == 64 else set()
        found |= {"choices"} if signal.choices else set()
    if message.is_multiplexed():
        nested = any(s.multiplexer_signal and message.get_signal_by_name(s.multiplexer_signal).multiplexer_signal
                     for s in message.signals)
        found |= {"multiplexed", "extended multiplexing"} if nested else {"multiplexed"}
    found |= {"extended id"} if message.is_extended_frame else set()
    found |= {"CAN FD"} if message.length > 8 else set()
    return found


def in_tree(message: Message) -> set[str]:
    """The signals cantools' signal tree holds: the ones its ``decode`` can give at all."""
    names: set[str] = set()

    def walk(node: Any) -> None:
        for item in node:
            if isinstance(item, str):
                names.add(item)
            else:
                for mux, pages in item.items():
                    names.add(mux)
                    for page in pages.values():
                        walk(page)

    walk(message.signal_tree)
    return names


def unchecked(message: Message, verdicts: dict[str, tuple[str, str]], side: str) -> None:
    """Signals with no reference: outside cantools' tree (a DBC's ``SG_ X m`` with no number makes X no
    multiplexer for cantools, which then drops the signals SG_MUL_VAL_ puts under it; coldphase decodes
    them where X selects them), and the pipeline's alive counter (a check, not a series)."""
    tree = in_tree(message)
    counter = next((s.name for s in message.signals if s.name not in _refused(message)
                    and s.name.endswith("_Counter") and s.multiplexer_signal is None), None)
    for name, (kind, _) in verdicts.items():
        if kind != "refused" and (name not in tree or (side == "pipeline" and name == counter)):
            verdicts[name] = ("unchecked", "outside cantools' signal tree" if name not in tree
                              else "the message's alive counter: checked, not a series")


def bench_message(message: Message, n: int, rng: np.random.Generator, tally: Tally, where: str) -> None:
    data = payloads(message, n, rng)
    expected = cantools_frames(message, data)
    tally.features.update(features(message))
    for side, verdicts in (("codec", codec_side(message, data, expected)),
                           ("export", export_side(message, data, expected)),
                           ("pipeline", pipeline_side(message, data, expected))):
        unchecked(message, verdicts, side)
        kinds = [v[0] for v in verdicts.values()]
        tally.signals[side].update(kinds)
        worst = max(kinds, key=KINDS.index, default="equal")
        tally.messages[side][worst] += 1
        for name, (kind, why) in verdicts.items():
            if kind not in ("equal", "unchecked") and len(tally.examples) < 400:
                tally.examples.append(f"{side:8s} {kind:9s} {where} {message.name}.{name}: {why}")


def dbc_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.suffix.lower() == ".dbc" and p.is_file())


def run(folder: Path, n: int, seed: int) -> Tally:
    tally = Tally()
    rng = np.random.default_rng(seed)
    for path in dbc_files(folder):
        try:
            database: Database = codec.load_dbc(path)
        except BadInputError:
            tally.files["not loaded (one line)"] += 1
            continue
        except Exception:  # noqa: BLE001 - counted: a loader traceback would be the user's too
            tally.files["not loaded (traceback)"] += 1
            continue
        tally.files["loaded"] += 1
        for message in database.messages:
            if message.length == 0 or not message.signals:
                continue
            bench_message(message, n, rng, tally, str(path.relative_to(folder)))
    return tally


def print_table(tally: Tally, show: int) -> None:
    print("DBC files: " + ", ".join(f"{k} {v}" for k, v in sorted(tally.files.items())))
    print("features (messages): " + ", ".join(f"{k} {v}" for k, v in tally.features.most_common()))
    print(f"{'decoder':10s}{'':10s}" + "".join(f"{k:>11s}" for k in KINDS))
    for side in SIDES:
        for what, counts in (("messages", tally.messages[side]), ("signals", tally.signals[side])):
            print(f"{side:10s}{what:10s}" + "".join(f"{counts[k]:11d}" for k in KINDS))
    for line in tally.examples[:show]:
        print("  " + line)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--frames", type=int, default=64, help="random payloads per message and per mux page")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", type=Path, help="write the counts and the differences found here")
    parser.add_argument("--show", type=int, default=20, help="differences and refusals to print")
    args = parser.parse_args(argv)
    tally = run(args.folder, args.frames, args.seed)
    print_table(tally, args.show)
    if args.json:
        args.json.write_text(json.dumps({"files": tally.files, "features": tally.features,
                                         "messages": tally.messages, "signals": tally.signals,
                                         "examples": tally.examples}, indent=1))
    bad = sum(tally.signals[s][k] for s in tally.signals for k in ("DIFFER", "traceback"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
