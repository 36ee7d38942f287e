"""A logger's decoded CAN signals as physical channels (INCA-style MF4) keep the DBC's range."""

from __future__ import annotations

import numpy as np

from coldphase.codec import load_dbc
from coldphase.records import FrameBatch, SignalBatch
from postproc import names
from postproc.pipeline.decode import decode


def test_an_open_thermocouple_in_a_decoded_channel_is_no_reading_and_said_so():
    """3276.7 degC is raw 0x7FFF, an open thermocouple (vehicle.dbc's [-200|1372]): NaN, with a note; a
    channel the DBC does not know keeps its values."""
    t = np.arange(5, dtype=np.int64) * 100_000_000
    values = np.column_stack([np.full(5, 3276.7), np.linspace(20.0, 24.0, 5), np.full(5, 5000.0)])
    batch = SignalBatch("CAN decoded", [names.HEAD, names.OIL, "LabOnly"], t, values, ["degC", "degC", "-"])
    decoded = decode(FrameBatch.empty(), {"CAN decoded": batch}, load_dbc(), 0)
    assert np.all(np.isnan(decoded.series[names.HEAD].values))
    assert decoded.series[names.OIL].values.tolist() == [20.0, 21.0, 22.0, 23.0, 24.0]
    assert decoded.series["LabOnly"].values.tolist() == [5000.0] * 5
    assert any(n.startswith(f"{names.HEAD} (CAN decoded): 5 samples outside the DBC's range") for n in decoded.notes)
