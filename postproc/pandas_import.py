"""pandas for a report's process, without pyarrow.

pandas imports pyarrow whenever it is installed (it is: the fleet table writes Parquet), to back its string
columns, and that import is 0.1-0.16 s of the 0.35-0.45 s pandas costs; a report, its figure drawers included,
never hands pandas an Arrow array or reads Parquet, and its string columns behave the same stored as Python
strings (bench_report.py: the same summary.json, CSVs and PNG bytes). pandas has no option for this, hence the
``sys.modules`` entry (as coldphase/can_import.py does for asammdf), present only while pandas loads: pyarrow
stays importable afterwards, and pandas then keeps its Python-stored strings.
"""

from __future__ import annotations

import importlib
import sys

_HIDDEN = "pyarrow"


def import_pandas_without_pyarrow() -> None:
    """Imports pandas now, unless pandas or pyarrow is already imported (then there is nothing to save, and a
    caller's pandas is left as it is)."""
    if "pandas" in sys.modules or _HIDDEN in sys.modules:
        return
    sys.modules[_HIDDEN] = None  # type: ignore[assignment]  # None in sys.modules: `import pyarrow` fails
    try:
        importlib.import_module("pandas")
    finally:
        del sys.modules[_HIDDEN]
