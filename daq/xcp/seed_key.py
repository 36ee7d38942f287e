"""Seed & key: unlocking the resources a production ECU locks (DAQ, CAL/PAG) before a recording or a calibration.

pyxcp does the exchange (GET_SEED, the key, UNLOCK: ``Master.cond_unlock``) with the ECU supplier's seed & key
library, the XCP_ComputeKeyFromSeed DLL INCA and CANape load, or with a Python function of (resource, seed)
-> key; here only which one the user gave (``--xcp-seed-key``), and every failure as one line.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from coldphase.errors import BadInputError, DeviceError

LIBRARY_SUFFIXES = (".dll", ".so", ".dylib")


def configure(app: Any, spec: str | None) -> None:
    """Gives pyxcp's configuration ``spec``: a library file, or ``module:function`` (importable from here)."""
    if spec is None:
        return
    path = Path(spec)
    if path.suffix.lower() in LIBRARY_SUFFIXES:
        if not path.is_file():
            raise BadInputError(f"--xcp-seed-key {spec}: no such library")
        app.general.seed_n_key_dll = str(path.resolve())
        return
    module_name, _, function_name = spec.partition(":")
    if not module_name or not function_name:
        raise BadInputError(f"--xcp-seed-key {spec!r}: give the ECU's seed & key library "
                            f"({', '.join(LIBRARY_SUFFIXES)}) or a Python function as module:function")
    try:
        function = getattr(importlib.import_module(module_name), function_name)
    except Exception as error:  # the user's module: not there, no such function, or its own code failing to load
        raise BadInputError(f"--xcp-seed-key {spec!r}: {type(error).__name__}: {error}") from None
    if not callable(function):
        raise BadInputError(f"--xcp-seed-key {spec!r} is not a function")
    app.general.seed_n_key_function = function


def unlock(master: Any, where: str, needed: tuple[str, ...]) -> None:
    """After CONNECT: of the ``needed`` resources (pyxcp's names: "daq", "calpag"), those the slave locks, unlocked
    with the configured library or function. Asked afresh each time (GET_STATUS): an ECU locks them again at every
    CONNECT, a reconnect's too. A locked resource the command does not use stays locked."""
    try:
        master.getStatus()
    except Exception:  # a slave that does not answer GET_STATUS says nothing of locks: as before
        return
    locked = [name for name, on in (master.currentProtectionStatus or {}).items() if on and name in needed]
    if not locked:
        return
    if not (master.seed_n_key_dll or master.seed_n_key_function):
        raise DeviceError(f"the XCP slave on {where} locks {', '.join(locked)} behind seed & key: give --xcp-seed-key "
                          "with the ECU supplier's seed & key library (.dll, .so) or a Python module:function")
    try:
        master.cond_unlock(",".join(locked))
    except Exception as error:  # ERR_ACCESS_LOCKED for a wrong key, the library's own failures
        text = str(error).strip().splitlines()
        raise DeviceError(f"the XCP slave on {where} did not unlock {', '.join(locked)} with --xcp-seed-key: "
                          f"{type(error).__name__}: {text[0] if text else ''}") from None
