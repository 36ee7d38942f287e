"""python-can (and cantools, which imports it) for a command-line process, without python-can's MF4 logger.

``import can`` imports ``can.io.mf4``, which imports asammdf if it can, and asammdf imports pandas:
1.7 s of a ``daq export`` that reads an MCAP run and writes Foxglove MCAP in 1.5 s, none of which it
uses. coldphase writes and reads MF4 through asammdf itself, never through python-can's
``MF4Writer``/``MF4Reader``, so a ``daq`` or ``postproc`` process imports python-can while asammdf is
hidden (a report of an .mcap run then imports no asammdf: 0.25 s less); asammdf stays importable for whoever
asks for it afterwards (the MF4 reader). python-can has no option for this, hence the
``sys.modules`` entry (Python's documented way to make an import fail, which python-can's
``except ImportError`` turns into "no MF4 logger").
"""

from __future__ import annotations

import importlib
import sys

_HIDDEN = "asammdf"


def import_can_without_mf4() -> None:
    """Imports python-can and cantools now, unless python-can or asammdf is already imported (then there
    is nothing to save and python-can's MF4 logger is left as it is)."""
    if "can" in sys.modules or _HIDDEN in sys.modules:
        return
    sys.modules[_HIDDEN] = None  # type: ignore[assignment]  # None in sys.modules: `import asammdf` fails
    try:
        importlib.import_module("cantools")
    finally:
        del sys.modules[_HIDDEN]
