"""A run file re-saved by another MCAP tool (what `mcap compress`, `mcap filter` or a viewer's export write:
another compression, no chunks, no summary section) reads the same, complete and without a note.

Before: a file whose messages stand outside chunks (the mcap Writer's ``use_chunking=False``) read as a run of
no frames, complete and silent; one closed without a summary section (the spec's footer with summary start 0)
was called damaged ("the footer is damaged: read record by record") and incomplete."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType, Writer
from tests.helpers.runfile_synth import assert_frames_equal, assert_signals_equal, frames, signals, write_all

from coldphase.runfile import open_writer, read_run

DBC = Path(__file__).resolve().parents[2] / "dbc" / "vehicle.dbc"
TEST_TOML = '[test]\ncycle = "FTP-75"\nambient_degC = -7.0\n'
LAYOUTS = {
    "lz4": dict(compression=CompressionType.LZ4),
    "uncompressed": dict(compression=CompressionType.NONE),
    "unchunked": dict(use_chunking=False),
    "no summary": dict(index_types=IndexType.NONE, use_statistics=False, use_summary_offsets=False,
                       repeat_channels=False, repeat_schemas=False),
}


def _resave(source: Path, target: Path, **layout) -> None:
    """Every record of ``source`` written again by the mcap library's Writer in another layout."""
    with open(source, "rb") as given, open(target, "wb") as out:
        reader = make_reader(given)
        writer = Writer(out, **layout)
        writer.start(profile=reader.get_header().profile, library="another tool")
        for attachment in reader.iter_attachments():
            writer.add_attachment(attachment.log_time, attachment.create_time, attachment.name,
                                  attachment.media_type, attachment.data)
        for metadata in reader.iter_metadata():
            writer.add_metadata(metadata.name, metadata.metadata)
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                               schemas.get(channel.schema_id, 0), channel.metadata)
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                               message.sequence)
        writer.finish()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> tuple[Path, tuple]:
    batch, sigs = frames(20_000, seed=3), signals(2_000, seed=3)
    path = tmp_path_factory.mktemp("own") / "run.mcap"
    with open_writer(path, dbc=DBC, test_toml=TEST_TOML, recorder={"name": "coldphase daq"}) as writer:
        write_all(writer, batch, sigs, step=1_999)
        writer.write_event(batch.timestamp_ns[5], "xcp_gap", "20 ms without DAQ")
        writer.write_quality({"0x0C0": {"checksum_errors": 2}})
    return path, (batch, sigs)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_a_run_resaved_in_another_layout_reads_the_same(recorded, tmp_path: Path, layout: str) -> None:
    path, (batch, sigs) = recorded
    original = read_run(path)
    resaved = tmp_path / "resaved.mcap"
    _resave(path, resaved, **LAYOUTS[layout])

    run = read_run(resaved)

    assert run.complete and run.notes == []
    assert_frames_equal(run.frames, batch)
    assert_signals_equal(run.signals, sigs)
    assert (run.events, run.quality, run.metadata) == (original.events, original.quality, original.metadata)
    assert run.attachments == original.attachments
