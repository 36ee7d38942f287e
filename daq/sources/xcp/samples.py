"""pyxcp's decoded DAQ rows -> the columns of a SignalBatch, integers kept exact.

pyxcp hands each sample over as a list of Python numbers; one ``np.array(rows, float64)``
for the whole batch is the fast way to the physical values, but it rounds an A_UINT64 or
A_INT64 above 2**53. Those are therefore taken apart, one ``np.fromiter`` per column in the
measurement's own dtype; an integer of 32 bits or less is exact in the float64 array and is cast
from it (a ``fromiter`` per column cost ~1 s per second of XCPlite struct_demo's 4,970 variables).
"""

from __future__ import annotations

import numpy as np

from daq.a2l.symbols import A2lMeasurement


def sample_columns(measurements: list[A2lMeasurement], rows: list[list], order: list[int]) -> list[np.ndarray]:
    """One column per measurement: ``rows[k][order[i]]`` is sample k of measurement i."""
    floats = None
    columns = []
    for i, m in enumerate(measurements):
        if m.integer and m.size == 8:
            at = order[i]
            columns.append(m.to_integer(np.fromiter((row[at] for row in rows), m.dtype.newbyteorder("="),
                                                    count=len(rows))))
            continue
        if floats is None:
            floats = np.array(rows, np.float64)
        if m.integer:
            columns.append(m.to_integer(floats[:, order[i]].astype(m.dtype.newbyteorder("="))))
            continue
        columns.append(np.asarray(m.to_physical(floats[:, order[i]]), np.float64))
    return columns
