"""python-can without its MF4 logger, and pandas without pyarrow, for a command-line process.

``import can`` imports ``can.io.mf4``, which imports asammdf if it can, and asammdf imports pandas:
1.7 s of a ``daq export`` that reads an MCAP run and writes Foxglove MCAP in 1.5 s, none of which it
uses. coldphase writes and reads MF4 through asammdf itself, never through python-can's
``MF4Writer``/``MF4Reader``, so a ``daq`` or ``postproc`` process imports python-can while asammdf is
hidden (a report of an .mcap run then imports no asammdf: 0.25 s less).

pandas 3 imports pyarrow whenever it is installed (it is: the fleet table writes Parquet), to store its string
columns, and that is 0.1-0.16 s of the 0.35-0.45 s pandas costs; a report, its figure drawers included, never
hands pandas an Arrow array or reads Parquet, and its string columns behave the same stored as Python strings
(bench_report.py: the same summary.json, CSVs and PNG bytes).

Neither library has an option for this, hence the ``sys.modules`` entry (Python's documented way to make an
import fail, which python-can's and pandas' ``except ImportError`` turn into "not installed"), present only while
the library loads: the hidden one stays importable for whoever asks for it afterwards (the MF4 reader, the fleet
table), and the library keeps what it decided at its import.
"""

from __future__ import annotations

import importlib
import sys


def import_can_without_mf4() -> None:
    """Imports python-can and cantools now, unless python-can or asammdf is already imported (then there
    is nothing to save and python-can's MF4 logger is left as it is)."""
    _import_hiding("cantools", hidden="asammdf", unless="can")


def import_pandas_without_pyarrow() -> None:
    """Imports pandas now, unless pandas or pyarrow is already imported (a caller's pandas is left as it is)."""
    _import_hiding("pandas", hidden="pyarrow", unless="pandas")


def _import_hiding(module: str, *, hidden: str, unless: str) -> None:
    if unless in sys.modules or hidden in sys.modules:
        return
    sys.modules[hidden] = None  # type: ignore[assignment]  # None in sys.modules: `import HIDDEN` fails
    try:
        importlib.import_module(module)
    finally:
        del sys.modules[hidden]
