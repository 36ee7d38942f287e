"""Seed & key on the simulated ECU, as a production ECU locks its resources (ASAM MCD-1 XCP part 2: GET_SEED,
UNLOCK, and GET_STATUS's resource protection status).

A real ECU's supplier hands the lab a seed & key library (INCA's and CANape's XCP_ComputeKeyFromSeed DLL);
``daq record --xcp-seed-key`` takes that library or a Python function. This ECU's algorithm is ``key`` below,
a stand-in for a supplier's (not a secret: the simulated vehicle's own): each byte of the seed XORed with a
constant and rotated by its resource. At each CONNECT the locked resources (``daq simulate --xcp-locked``) are
locked again; a wrong key answers ERR_ACCESS_LOCKED and ends the session, as the standard asks.
"""

from __future__ import annotations

import os
import struct

from daq.sim.ecu.xcp_slave.errors import ERR_ACCESS_LOCKED, ERR_OUT_OF_RANGE, XcpCommandError

RESOURCES = {"calpag": 0x01, "daq": 0x04, "stim": 0x08, "pgm": 0x10}  # the protection status bits
SEED_BYTES = 4
_MASK = 0x5A


def key(resource: int, seed: bytes) -> bytes:
    """The simulated ECU's key for ``seed`` of ``resource``: what a supplier's library computes for its ECU."""
    return bytes(((b ^ _MASK) + resource + k) & 0xFF for k, b in enumerate(seed))


def locked_mask(names: str) -> int:
    """``"daq,calpag"`` -> the protection status bits; an unknown name is the caller's BadInputError."""
    mask = 0
    for name in (n.strip().lower() for n in names.split(",") if n.strip()):
        if name not in RESOURCES:
            raise ValueError(f"{name!r} is not one of {', '.join(RESOURCES)}")
        mask |= RESOURCES[name]
    return mask


class SeedKeyLock:
    """The protection status of one session: what CONNECT locks, GET_SEED asks about, UNLOCK frees."""

    def __init__(self, locked_at_connect: int) -> None:
        self.locked_at_connect = locked_at_connect
        self.status = locked_at_connect
        self._pending: tuple[int, bytes] | None = None  # (resource, seed) of the last GET_SEED

    def connect(self) -> None:
        self.status, self._pending = self.locked_at_connect, None

    def check(self, resource: int) -> None:
        """A command of ``resource`` while it is locked: ERR_ACCESS_LOCKED."""
        if self.status & resource:
            raise XcpCommandError(ERR_ACCESS_LOCKED, f"resource 0x{resource:02X} is locked: seed and key first")

    def get_seed(self, mode: int, resource: int) -> bytes:
        """GET_SEED's answer after its PID: length, then the seed (empty for a resource not locked)."""
        if mode != 0 or resource not in RESOURCES.values():
            raise XcpCommandError(ERR_OUT_OF_RANGE, "GET_SEED of one resource, first part only")
        if not self.status & resource:
            return struct.pack("<B", 0)
        seed = os.urandom(SEED_BYTES)
        self._pending = resource, seed
        return struct.pack("<B", len(seed)) + seed

    def unlock(self, length: int, data: bytes) -> bytes:
        """UNLOCK's answer after its PID (the protection status left); a wrong key raises ERR_ACCESS_LOCKED."""
        pending, self._pending = self._pending, None
        if pending is None or length != SEED_BYTES or data[:length] != key(*pending):
            raise XcpCommandError(ERR_ACCESS_LOCKED, "wrong key")
        self.status &= ~pending[0]
        return struct.pack("<B", self.status)
