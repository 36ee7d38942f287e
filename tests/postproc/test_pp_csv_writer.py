"""The report's CSVs of all-float tables come from one %-format a row: the bytes pandas' ``to_csv`` writes,
odd values (NaN, signed zero, infinities, tiny and large numbers) and quoted column names included."""

from __future__ import annotations

import numpy as np
import pandas as pd

from postproc.report.summary import FLOAT_FORMAT, _write_floats


def test_the_fast_csv_writer_writes_what_pandas_writes(ftp_runs, analysis_of, tmp_path):
    o = analysis_of(ftp_runs[25.0])
    odd = pd.DataFrame({"a b": [1.0, np.nan, -0.0, np.inf, -np.inf, 1e-300, 123456789.0, 0.1],
                        'c,"d': [np.nan] * 8, "e": [2.5] * 8})
    empty = pd.DataFrame({"x": np.array([], dtype=float)})
    for name, table in {"cold": o.analysis.cold, "odd": odd, "empty": empty}.items():
        _write_floats(table, tmp_path / f"{name}.fast.csv")
        table.to_csv(tmp_path / f"{name}.pandas.csv", index=False, float_format=FLOAT_FORMAT)
        assert (tmp_path / f"{name}.fast.csv").read_bytes() == (tmp_path / f"{name}.pandas.csv").read_bytes()
    assert (tmp_path / "odd.fast.csv").read_text().splitlines()[:3] == ['a b,"c,""d",e', "1,,2.5", ",,2.5"]
