"""Every parameter of a large A2L is resolved from tables read once (``daq/a2l/cal_tables.py``), not by a
chain of queries per name: counted with sqlite3's trace callback on the cached database, whose statements
for 300 generated parameters name none of them and read no table twice; the parameters themselves checked
by their numbers (address, shape, axes, type, segment)."""

from __future__ import annotations

import numpy as np

from daq.a2l.cal_names import characteristic, supported_parameters
from daq.a2l.database import load_a2l
from daq.sim.ecu.calibration import CAL_BASE
from tests.helpers.calibration_a2l import FIRST, generated_calibration_a2l

COUNT = 300
SEGMENT = 0x4000


def _statements(a2l, action):
    """(what ``action()`` returns, the SQL statements it ran on the A2L's database)."""
    ran: list[str] = []
    a2l.db.set_trace_callback(ran.append)
    try:
        return action(), ran
    finally:
        a2l.db.set_trace_callback(None)


def test_every_parameter_of_a_large_a2l_from_a_fixed_few_queries(tmp_path):
    path = tmp_path / "generated.a2l"
    path.write_text(generated_calibration_a2l(COUNT, SEGMENT), encoding="latin-1")
    a2l = load_a2l(path)
    found, ran = _statements(a2l, lambda: supported_parameters(a2l))
    generated = [c for c in found if c.name.startswith("Gen_")]
    assert len(generated) == COUNT and len(found) > COUNT  # the car's own ones too
    assert not [q for q in ran if "Gen_" in q]  # no query per name (300 names were > 3,000 statements)
    assert len(set(ran)) == len(ran) < 60, ran  # each table once; beside them one read per COMPU_METHOD
    by_name = {c.name: c for c in generated}
    value, block, curve, mapped = (by_name[f"Gen_{i:04d}"] for i in range(4))
    assert (value.kind, value.shape, value.address, value.size) == ("VALUE", (), CAL_BASE + FIRST, 2)
    assert (block.kind, block.shape, block.address) == ("VAL_BLK", (16,), CAL_BASE + FIRST + 2)
    assert (curve.kind, curve.shape, curve.address) == ("CURVE", (16,), CAL_BASE + FIRST + 34)
    assert np.array_equal(curve.axes[0], np.arange(0, 160, 10))
    assert (mapped.kind, mapped.shape, mapped.size) == ("MAP", (8, 8), 128)
    assert [a.tolist() for a in mapped.axes] == [list(range(0, 80, 10))] * 2
    last = by_name[f"Gen_{COUNT - 1:04d}"]
    assert last.address == CAL_BASE + FIRST + (COUNT // 4) * (2 + 32 + 32 + 128) - 128
    assert {(c.datatype, c.dtype.str, c.limits(), c.segment.name) for c in generated} == {
        ("UWORD", "<u2", (0, 65535), "EcuCal")}
    one, ran = _statements(a2l, lambda: characteristic(a2l, "Gen_0003"))
    assert (one.name, one.address, one.shape) == ("Gen_0003", mapped.address, (8, 8))
    assert ran == []  # the tables are kept on the loaded A2L: a later name costs no query
