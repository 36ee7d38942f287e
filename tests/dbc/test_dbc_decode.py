"""coldphase's DBC decoder frame by frame against cantools' ``Message.decode`` on DBCs others wrote
(``fixtures/others.dbc``: excerpts of commaai/opendbc and cantools' test files, see fixtures/README.md).

A multiplexed signal exists only in the frames whose multiplexer chain selects it: cantools leaves it
out of the others, and so must every consumer (the pipeline's series, the export's columns).
"""

from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, cast

import can
import numpy as np
import pyarrow.parquet as pq
import pytest

from coldphase.codec import decode_message, load_dbc, needed_bytes, refusals
from coldphase.dbcs import Bound, Databases
from coldphase.records import FLAG_EXTENDED, FLAG_FD, FrameBatch
from postproc.pipeline.decode import decode
from tests.helpers.paths import REPO

OTHERS = Path(__file__).parent / "fixtures" / "others.dbc"
DB = load_dbc(OTHERS)
FD_DLC = {12: 9, 16: 10, 20: 11, 24: 12, 32: 13, 48: 14, 64: 15}


def _payloads(name: str, n: int, seed: int) -> np.ndarray:
    """n random payloads of the message; its multiplexers' pages each come up (the low bits of byte 0)."""
    message = DB.get_message_by_name(name)
    data = np.random.default_rng(seed).integers(0, 256, (n, message.length), dtype=np.uint8)
    if name == "VCFRONT_LVPowerState":
        data[:, 0] = (data[:, 0] & 0xE0) | np.arange(n) % 3  # pages 0 and 1, and 2: a page the DBC lacks
    if name == "ext_MUX_cascaded":
        data[:, 0] = np.arange(n) % 4  # MUX_A 0..3: 1 selects muxed_A_1, 2 muxed_A_2_MUX_B and its own pages
        data[:, 1] = np.arange(n) // 4 % 3
    return data


def _cantools(name: str, data: np.ndarray) -> list[dict | None]:
    message = copy.deepcopy(DB.get_message_by_name(name))
    # cantools refuses every frame of a message with a signal past its length: checked without that signal
    message.signals[:] = [s for s in message.signals if s.name != "PastTheEnd"]
    message.refresh(strict=False)
    out: list[dict | None] = []
    for row in data:
        try:
            out.append(cast(dict, message.decode(bytes(row), decode_choices=False, allow_truncated=True)))
        except Exception:  # noqa: BLE001 - cantools refuses a multiplexer id no page declares
            out.append(None)
    return out


def _equal(got: float, want: Any) -> bool:
    return want is None and math.isnan(got) or want is not None and (got == float(want) or math.isnan(got)
                                                                     and math.isnan(float(want)))


@pytest.mark.parametrize("name", [m.name for m in DB.messages])
def test_every_signal_equals_cantools_in_every_frame_and_is_absent_where_not_selected(name):
    """The export's decoder: NaN exactly where cantools has no value (another page's frame)."""
    message = DB.get_message_by_name(name)
    data = _payloads(name, 240, seed=len(name))
    decoded = decode_message(data, message)
    for k, want in enumerate(_cantools(name, data)):
        for signal in message.signals:
            if signal.name == "PastTheEnd":
                assert signal.name not in decoded
                continue
            if want is None and (signal.multiplexer_signal is None or signal.is_multiplexer):
                continue  # cantools refused the frame (a page no multiplexer declares): no reference for these
            expected = None if want is None else want.get(signal.name)  # else: under a page that is not there
            assert _equal(float(decoded[signal.name][k]), expected), (signal.name, k)


def test_the_multiplexer_pages_hold_the_values_cantools_gives():
    """Counts that say the test above looked at real pages: VCFRONT's page 0 signals in a third of the frames."""
    data = _payloads("VCFRONT_LVPowerState", 240, seed=7)
    decoded = decode_message(data, DB.get_message_by_name("VCFRONT_LVPowerState"))
    assert np.count_nonzero(~np.isnan(decoded["VCFRONT_parkLVState"])) == 80  # m0
    assert np.count_nonzero(~np.isnan(decoded["VCFRONT_cpLVRequest"])) == 80  # m1, the same bits
    assert np.count_nonzero(~np.isnan(decoded["VCFRONT_vehiclePowerState"])) == 240
    cascaded = decode_message(_payloads("ext_MUX_cascaded", 240, seed=1), DB.get_message_by_name("ext_MUX_cascaded"))
    assert np.count_nonzero(~np.isnan(cascaded["muxed_A_2_MUX_B"])) == 60
    assert np.count_nonzero(~np.isnan(cascaded["muxed_B_0"])) == 20  # MUX_A 2 and muxed_A_2_MUX_B 0


def test_a_signal_past_its_message_is_refused_in_one_line_and_the_others_decoded():
    message = DB.get_message_by_name("Wide_FD")
    assert refusals(message) == ["Wide_FD.PastTheEnd: not decoded: ends in byte 65, past the message's 64 bytes"]
    assert needed_bytes(message) == 44  # Float64Motorola's last byte


def test_a_signal_under_a_multiplexer_past_its_message_is_refused_with_it():
    """The multiplexer cannot be read, so neither can its pages: both refused in one line, the rest decoded
    (the page was once kept, and reading its multiplexer's bytes raised IndexError)."""
    db = load_dbc(text='VERSION ""\nBS_:\nBU_: A\nBO_ 100 M: 2 A\n SG_ Mux M : 16|8@1+ (1,0) [0|0] "" A\n'
                       ' SG_ Page m1 : 0|8@1+ (1,0) [0|0] "" A\n SG_ Plain : 8|8@1+ (1,0) [0|0] "" A\n')
    message = db.get_message_by_name("M")
    assert sorted(refusals(message)) == ["M.Mux: not decoded: ends in byte 3, past the message's 2 bytes",
                                         "M.Page: not decoded: its multiplexer Mux is not decoded"]
    decoded = decode_message(np.array([[7, 9], [8, 10]], dtype=np.uint8), message)
    assert list(decoded) == ["Plain"] and decoded["Plain"].tolist() == [9.0, 10.0]


def _batch(name: str, data: np.ndarray) -> FrameBatch:
    message = DB.get_message_by_name(name)
    n, length = data.shape
    flags = (FLAG_FD if length > 8 else 0) | (FLAG_EXTENDED if message.is_extended_frame else 0)
    table = np.pad(data, ((0, 0), (0, 64 - length))) if length > 8 else data
    return FrameBatch(np.arange(n, dtype=np.int64) * 10_000_000, np.zeros(n, np.uint8),
                      np.full(n, message.frame_id, np.uint32), np.full(n, flags, np.uint8),
                      np.full(n, FD_DLC.get(length, length), np.uint8), np.ascontiguousarray(table))


@pytest.mark.parametrize("name", ["VCFRONT_LVPowerState", "ext_MUX_cascaded", "Wide_FD", "Message64big",
                                  "DAS_steeringControl"])
def test_the_pipeline_has_a_sample_exactly_where_cantools_has_a_value(name):
    """A report's series: a muxed signal's samples are the frames of its page, each equal to cantools'."""
    message = DB.get_message_by_name(name)
    data = _payloads(name, 240, seed=3)
    decoded = decode(_batch(name, data), {}, Databases([Bound(message, None, contract=False)]), 0)
    expected = _cantools(name, data)
    assert ("Wide_FD.PastTheEnd: not decoded: ends in byte 65, past the message's 64 bytes" in decoded.notes) \
        == (name == "Wide_FD")
    for signal in message.signals:
        series = decoded.series.get(signal.name)
        if series is None:  # the alive counter (a check) and the refused signal
            assert signal.name.endswith("Counter") or signal.name == "PastTheEnd"
            continue
        frames = np.rint(series.time_s / 0.01).astype(int).tolist()
        if signal.multiplexer_signal is None:  # in every frame, those cantools refuses too
            assert frames == list(range(len(expected))), signal.name
        wanted = [k for k, e in enumerate(expected) if e is not None and signal.name in e]
        assert [k for k in frames if expected[k] is not None] == wanted, signal.name
        for k, value in zip(frames, series.values):
            if expected[k] is not None:
                assert _equal(value, expected[k][signal.name]) or math.isnan(value), (signal.name, k)  # NaN: range


def _cli(tool: str, *args: object) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", f"{tool}.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)})


@pytest.fixture(scope="module")
def muxed_log(tmp_path_factory) -> tuple[Path, list[tuple[str, bytes]]]:
    """A BLF written by python-can: VCFRONT (pages 0, 1, 2) and the cascaded extended-id message, interleaved."""
    path = tmp_path_factory.mktemp("mux") / "mux.blf"
    vcfront, cascaded = _payloads("VCFRONT_LVPowerState", 30, seed=5), _payloads("ext_MUX_cascaded", 30, seed=6)
    index = np.arange(30)
    vcfront[:, 0] = (vcfront[:, 0] & 0xE0) | index % 2  # pages 0 and 1 (a page the DBC lacks: the test above)
    cascaded[:, 0], cascaded[:, 1] = 1 + index % 2, index // 2 % 2  # MUX_A 1 and 2; under 2, muxed_A_2_MUX_B 0, 1
    frames = [(name, bytes(table[j])) for j in range(30)
              for name, table in (("VCFRONT_LVPowerState", vcfront), ("ext_MUX_cascaded", cascaded))]
    with can.BLFWriter(str(path)) as writer:
        for k, (name, data) in enumerate(frames):
            message = DB.get_message_by_name(name)
            writer.on_message_received(can.Message(timestamp=1.0 + 0.01 * k, arbitration_id=message.frame_id,
                                                   is_extended_id=message.is_extended_frame, data=data, channel=0))
    return path, frames


def _by_frame(frames: list[tuple[str, bytes]]) -> list[tuple[str, dict]]:
    return [(name, cast(dict, DB.get_message_by_name(name).decode(data, decode_choices=False)))
            for name, data in frames]


def test_csv_and_parquet_exports_hold_cantools_values_and_nothing_where_a_page_has_none(muxed_log, tmp_path):
    """Every row is one frame: its page's signals equal cantools', the other pages' empty (CSV) or null."""
    log, frames = muxed_log
    expected = _by_frame(frames)
    names = [s.name for m in ("VCFRONT_LVPowerState", "ext_MUX_cascaded") for s in DB.get_message_by_name(m).signals]
    for suffix in ("csv", "parquet"):
        out = tmp_path / f"mux.{suffix}"
        done = _cli("daq", "export", log, out, "--to", suffix, "--dbc", OTHERS)
        assert done.returncode == 0, done.stderr
        table = pq.read_table(out) if suffix == "parquet" else None
        rows = table.to_pylist() if table is not None else _csv_rows(out)
        assert len(rows) == len(frames) == 60
        for row, (name, want) in zip(rows, expected):
            for signal in names:
                got = row.get(signal)
                got = None if got in ("", None) else float(got)
                mine = DB.get_message_by_name(name).get_signal_by_name(signal) if signal in _signals(name) else None
                if mine is None:
                    continue  # the other message's column holds that message's last frame (zero-order hold)
                assert got == (float(want[signal]) if signal in want else None), (suffix, name, signal)


def _signals(name: str) -> set[str]:
    return {s.name for s in DB.get_message_by_name(name).signals}


def _csv_rows(path: Path) -> list[dict]:
    import csv

    with path.open(newline="") as handle:
        return [{k.split(" [")[0]: v for k, v in row.items()} for row in csv.DictReader(handle)]


def test_postproc_channels_counts_a_muxed_signals_samples_as_its_pages_frames(muxed_log):
    log, frames = muxed_log
    done = _cli("postproc", "channels", log, "--dbc", OTHERS, "--json")
    assert done.returncode == 0, done.stderr
    listed = json.loads(done.stdout)
    text = json.dumps(listed)
    assert "VCFRONT_parkLVState" in text and "muxed_B_0" in text
    expected = _by_frame(frames)
    samples = {name: sum(1 for _, want in expected if name in want)
               for name in ("VCFRONT_parkLVState", "VCFRONT_cpLVRequest", "muxed_A_1", "muxed_B_0", "MUX_A")}
    assert samples == {"VCFRONT_parkLVState": 15, "VCFRONT_cpLVRequest": 15, "muxed_A_1": 15, "muxed_B_0": 8,
                       "MUX_A": 30}
    channels = {c["channel"]: c for c in listed["channels"]}
    for name, n in samples.items():
        assert channels[name]["samples"] == n, (name, channels[name])


def test_foxglove_leaves_a_muxed_signal_out_of_a_frame_of_another_page(muxed_log, tmp_path):
    from mcap.reader import make_reader

    log, frames = muxed_log
    out = tmp_path / "mux.mcap"
    done = _cli("daq", "export", log, out, "--to", "foxglove", "--dbc", OTHERS)
    assert done.returncode == 0, done.stderr
    with out.open("rb") as handle:
        got = [(channel.topic, json.loads(message.data)) for _, channel, message
               in make_reader(handle).iter_messages(log_time_order=True) if channel.topic.startswith("/vehicle/")]
    expected = _by_frame(frames)
    assert len(got) == len(expected) == 60
    for (topic, fields), (name, want) in zip(got, expected):
        assert topic == f"/vehicle/{name}"
        assert fields == {k: float(v) for k, v in want.items()}, name


def test_the_live_view_leaves_an_absent_can_signal_out_and_nulls_an_ecu_nan():
    """`daq record --live` writes the export's JSON: a CAN message's field with no value is left out."""
    from daq.live.topics import json_rows

    values = np.array([[1.5, np.nan], [np.nan, 2.0]])
    assert json_rows(["a", "b"], values, omit_absent=True) == [b'{"a":1.5}', b'{"b":2.0}']
    assert json_rows(["a", "b"], values) == [b'{"a":1.5,"b":null}', b'{"a":null,"b":2.0}']


def test_the_recorders_checks_take_no_counter_from_a_page_or_past_the_message():
    """daq record's checks: a multiplexed counter would jump across the other pages' frames."""
    from daq.recorder.checks import rules_from_dbc

    text = OTHERS.read_text() + """
BO_ 1536 Paged: 8 Vector__XXX
 SG_ Page M : 0|2@1+ (1,0) [0|3] "" Vector__XXX
 SG_ Paged_Counter m1 : 8|4@1+ (1,0) [0|15] "" Vector__XXX

BO_ 1537 Short: 2 Vector__XXX
 SG_ Short_Counter : 24|4@1+ (1,0) [0|15] "" Vector__XXX
"""
    rules = rules_from_dbc(load_dbc(text=text))
    assert rules[0x600].counter is None and rules[0x601].counter is None


def test_a_refused_signal_is_one_line_and_its_messages_other_signals_are_exported(tmp_path):
    """CAN FD frames of Wide_FD (64 bytes, 9-byte Motorola and Intel signals) in a BLF: every signal but the
    one past the message equals cantools, and that one is named once in a note, no traceback."""
    message = DB.get_message_by_name("Wide_FD")
    data = _payloads("Wide_FD", 20, seed=9)
    log = tmp_path / "fd.blf"
    with can.BLFWriter(str(log)) as writer:
        for k, row in enumerate(data):
            writer.on_message_received(can.Message(timestamp=1.0 + 0.01 * k, arbitration_id=message.frame_id,
                                                   is_extended_id=True, is_fd=True, data=bytes(row), channel=0))
    note = "Wide_FD.PastTheEnd: not decoded: ends in byte 65, past the message's 64 bytes"
    out = tmp_path / "fd.parquet"
    done = _cli("daq", "export", log, out, "--to", "parquet", "--dbc", OTHERS)
    assert done.returncode == 0 and done.stderr.count(note) == 1 and "Traceback" not in done.stderr, done.stderr
    rows = pq.read_table(out).to_pylist()
    expected = _cantools("Wide_FD", data)
    assert len(rows) == 20 and "PastTheEnd" not in rows[0]
    for row, want in zip(rows, expected):
        assert want is not None
        for name in ("WideMotorola", "WideIntel", "Unsigned64", "Float32", "Float64Motorola"):
            assert _equal(row[name], want[name]), name
    listed = _cli("postproc", "channels", log, "--dbc", OTHERS, "--json")
    assert listed.returncode == 0, listed.stderr
    assert note in json.loads(listed.stdout)["notes"]
