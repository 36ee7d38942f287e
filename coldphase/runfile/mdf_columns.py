"""What one channel of an MDF raster group gives the run: its columns, with the file's invalid samples absent.

MDF 4 invalidation bits mark samples the logger had no valid value for (a DAQ list that did not arrive, a signal
not yet available): asammdf returns them beside the samples, which hold whatever the record had. Those samples
are absent here (NaN), as the MDF tools show them: read as values, they would be silently wrong.

A channel array (an ASAM CA block: a curve or map the ECU was measured with, a HIL model's matrix output) comes
from asammdf as one record whose first field is the array, its axes beside it. Each element becomes a column,
named as an A2L element is (``KF5[1][0]``: what ``daq record --measure`` and a channel map name it), through the
channel's conversion. asammdf also lists an element channel of that name for each element, but it places them
with the array's dimensions in the wrong order (``ChannelArrayBlock._factors`` reverses the column-oriented
factors, so a row-oriented 6 x 8 map's ``KF5[1][0]`` reads element 6, not 8: CANape's and dSPACE's example files
in the ASAM set); the record follows the block's layout, so the elements come from it and those channels are
skipped (mf4_format.py's reader). A structure whose members the file lists as channels is read through them; what
holds no number (strings, byte arrays, CANopen dates) is named in one note, never dropped without a word.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from asammdf.blocks.v4_blocks import ChannelArrayBlock

from coldphase.runfile import mdf_physical

NUMERIC_KINDS = "biuf"
MAX_ELEMENTS = 4_096  # a channel array's elements read at most, as for an A2L array (docs/recording.md)


@dataclass(frozen=True)
class Column:
    """One scalar column of a channel: its name in the run, its raw values and what they mean physically."""

    name: str
    raw: np.ndarray  # 1-D, as stored (the checksum of the project's own files is over these)
    value: mdf_physical.Physical
    invalid: np.ndarray | None  # bool per sample: the file marks that sample invalid


@dataclass(frozen=True)
class ChannelRead:
    columns: list[Column]
    unread: str = ""  # why the channel gives no column (empty: it has columns, or its members are read)


def channel_columns(signal: Any, channel: Any, channel_names: set[str]) -> ChannelRead:
    """``signal``: asammdf's ``MDF.get(..., raw=True)`` of ``channel``; ``channel_names``: the group's other
    channels' names (where a structure's members are read)."""
    samples = signal.samples
    name = channel.name.split("\\")[0]  # INCA's "Name\Device": the contract name is before the backslash
    invalid = invalid_samples(signal, len(samples))
    if samples.dtype.names:
        first = samples.dtype.names[0]
        if first == channel.name and samples.dtype.fields[first][0].shape:
            return _array(name, samples[first], channel, invalid)
        if set(samples.dtype.names) <= channel_names:
            return ChannelRead([])
        return ChannelRead([], f"a structure of {', '.join(samples.dtype.names[:4])}")
    if samples.ndim != 1:
        return ChannelRead([], f"a byte array of {samples.shape[1]} bytes")
    if samples.dtype.kind not in NUMERIC_KINDS:
        return ChannelRead([], "texts" if samples.dtype.kind in "SUO" else f"{samples.dtype} values")
    return ChannelRead([Column(name, samples, mdf_physical.physical(channel.conversion, samples), invalid)])


def _array(name: str, values: np.ndarray, channel: Any, invalid: np.ndarray | None) -> ChannelRead:
    """A channel array's elements, last index fastest, each through the channel's conversion."""
    shape = values.shape[1:]
    if values.dtype.kind not in NUMERIC_KINDS:
        return ChannelRead([], f"an array of {values.dtype} values")
    if int(np.prod(shape)) > MAX_ELEMENTS:
        return ChannelRead([], f"an array of {int(np.prod(shape))} elements (more than {MAX_ELEMENTS})")
    flat = values.reshape(len(values), -1)  # C order: the same order as np.ndindex's
    columns = []
    for k, index in enumerate(np.ndindex(*shape)):
        raw = np.ascontiguousarray(flat[:, k])
        element = name + "".join(f"[{i}]" for i in index)
        columns.append(Column(element, raw, mdf_physical.physical(channel.conversion, raw), invalid))
    return ChannelRead(columns)


def asammdf_elements(group: Any) -> set[int]:
    """Positions of the element channels asammdf adds after each channel array (copies of the array's own
    channel block, so at its address), which the array's record replaces."""
    arrays = {channel.address for channel, dependency in zip(group.channels, group.channel_dependencies)
              if dependency and isinstance(dependency[0], ChannelArrayBlock)}
    firsts = {channel.address: position for position, channel in reversed(list(enumerate(group.channels)))}
    return {position for position, channel in enumerate(group.channels)
            if channel.address in arrays and firsts[channel.address] != position}


def invalid_samples(signal: Any, n: int) -> np.ndarray | None:
    """The samples an asammdf ``Signal`` read with ``ignore_invalidation_bits=True`` marks invalid, or None."""
    bits = getattr(signal, "invalidation_bits", None)
    if bits is None:
        return None
    bits = np.asarray(bits, dtype=bool).reshape(-1)
    return bits if bits.shape == (n,) and bits.any() else None
