"""Allocating the planned DAQ lists on the slave, a refusal named in one line.

With dynamic DAQ configuration the standard lets GET_DAQ_PROCESSOR_INFO's MAX_DAQ count only
the lists allocated so far (an open-source slave answers MAX_DAQ = MIN_DAQ = 0 before
ALLOC_DAQ), so a dynamic slave's real limit is what ALLOC_DAQ / ALLOC_ODT / ALLOC_ODT_ENTRY
accept. pyxcp sends them inside ``policy.setup()``; the last one sent is remembered so that
an ERR_MEMORY_OVERFLOW says which request the ECU could not hold.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pyxcp.types import XcpResponseError

from coldphase.errors import DeviceError

# pyxcp Master method -> the command's name and its arguments' meaning
ALLOC_COMMANDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "allocDaq": ("ALLOC_DAQ", ("DAQ lists",)),
    "allocOdt": ("ALLOC_ODT", ("DAQ list", "ODTs")),
    "allocOdtEntry": ("ALLOC_ODT_ENTRY", ("DAQ list", "ODT", "entries")),
}


def _describe(method: str, args: tuple[Any, ...]) -> str:
    command, labels = ALLOC_COMMANDS[method]
    if len(labels) == 1:
        return f"{command} of {args[0]} {labels[0]}"
    *where, what = labels
    place = ", ".join(f"{label} {value}" for label, value in zip(where, args))
    return f"{command} of {args[-1]} {what} ({place})"


def _remembering(call: Callable[..., Any], method: str, last: list[str]) -> Callable[..., Any]:
    def remembered(*args: Any) -> Any:
        last[:] = [_describe(method, args)] if method in ALLOC_COMMANDS else []  # SET_DAQ_PTR: allocation done
        return call(*args)
    return remembered


def _asked(policy: Any) -> str:
    odts = [odt for daq_list in policy.daq_lists for odt in daq_list.measurements_opt]
    entries = sum(len(odt.entries) for odt in odts)
    return f"{len(policy.daq_lists)} DAQ lists, {len(odts)} ODTs, {entries} ODT entries"


def allocate(policy: Any) -> None:
    """``policy.setup()`` (FREE_DAQ, ALLOC_*, WRITE_DAQ); a refused allocation is a DeviceError."""
    master = policy.xcp_master
    last: list[str] = []
    tracked = (*ALLOC_COMMANDS, "setDaqPtr")
    for method in tracked:
        setattr(master, method, _remembering(getattr(master, method), method, last))
    try:
        policy.setup()
    except XcpResponseError as error:
        code = str(error.get_error_code())
        if not last or code not in ("ERR_MEMORY_OVERFLOW", "ERR_OUT_OF_RANGE"):
            raise
        raise DeviceError(f"the ECU refused {last[0]} with {code}: its DAQ memory cannot hold "
                          f"the measurement ({_asked(policy)}); measure fewer variables or rasters") from error
    finally:
        for method in tracked:
            delattr(master, method)  # the class's own methods again
