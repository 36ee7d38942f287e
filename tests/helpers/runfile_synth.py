"""Synthetic run content for the run-file tests: every frame kind the formats must carry.

Deterministic per seed, built with numpy in well under a second for 1M frames.
"""

from __future__ import annotations

import numpy as np

from coldphase.records import (FLAG_BRS, FLAG_ERROR, FLAG_ESI, FLAG_EXTENDED, FLAG_FD, FLAG_REMOTE, FLAG_RX,
                         FrameBatch, SignalBatch, XcpDaqBatch)

T0_NS = 1_760_000_000_123_456_789  # an epoch time with every digit significant
CONTRACT_IDS = np.array([0x0C0, 0x0D0, 0x1A0, 0x2B0, 0x3C0, 0x6E0], np.uint32)


def frames(n: int, seed: int = 0, fd: bool = True) -> FrameBatch:
    """Mixed traffic: contract ids, other 11-bit ids, 10 % extended, 5 % FD (up to 64 bytes,
    with BRS/ESI), 1 % error frames, 1 % remote frames, two channels, some Tx.
    Timestamps strictly increase (1-400 us apart); bytes past each payload are zero."""
    rng = np.random.default_rng(seed)
    stamps = T0_NS + np.cumsum(rng.integers(1_000, 400_000, n))
    extended = rng.random(n) < 0.10
    is_fd = (rng.random(n) < 0.05) if fd else np.zeros(n, bool)
    error = rng.random(n) < 0.01
    remote = (rng.random(n) < 0.01) & ~error & ~is_fd
    ids = np.where(extended, rng.integers(0, 1 << 29, n),
                   np.where(rng.random(n) < 0.7, CONTRACT_IDS[rng.integers(0, 6, n)], rng.integers(0, 2048, n)))
    flags = (extended * FLAG_EXTENDED | is_fd * FLAG_FD | (is_fd & (rng.random(n) < 0.5)) * FLAG_BRS
             | (is_fd & (rng.random(n) < 0.1)) * FLAG_ESI | error * FLAG_ERROR | remote * FLAG_REMOTE
             | (rng.random(n) < 0.95) * FLAG_RX).astype(np.uint8)
    dlc = np.where(is_fd, rng.integers(0, 16, n), np.where(rng.random(n) < 0.8, 8, rng.integers(0, 9, n)))
    dlc[is_fd & (rng.random(n) < 0.5)] = 15  # plenty of full 64-byte FD frames
    batch = FrameBatch(stamps.astype(np.int64), rng.integers(0, 2, n).astype(np.uint8), ids.astype(np.uint32),
                       flags, dlc.astype(np.uint8), np.zeros((n, 64 if fd else 8), np.uint8))
    valid = np.arange(batch.data.shape[1])[None, :] < batch.lengths()[:, None]
    batch.data[valid] = rng.integers(0, 256, int(valid.sum()), dtype=np.uint8)
    return batch


def signals(n: int, seed: int = 0) -> dict[str, SignalBatch]:
    """The contract's ECU variables on their rasters, n samples of the 10 ms raster."""
    rng = np.random.default_rng(seed + 1)
    fast = SignalBatch("10ms", ["IgnAngleAct", "IgnAngleMbt", "ExhValveOpen", "LambdaAct", "InjFuelMassFlow"],
                       T0_NS + np.arange(n, dtype=np.int64) * 10_000_000 + 17,
                       rng.normal(size=(n, 5)), ["deg BTDC", "deg BTDC", "deg", "-", "g/s"])
    slow_n = max(1, n // 10)
    slow = SignalBatch("100ms", ["CatHeatActive"], T0_NS + np.arange(slow_n, dtype=np.int64) * 100_000_000 + 3,
                       (rng.random((slow_n, 1)) < 0.3).astype(np.float64), ["-"])
    return {"10ms": fast, "100ms": slow}


def xcp(n: int, seed: int = 0) -> XcpDaqBatch:
    rng = np.random.default_rng(seed + 2)
    length = rng.integers(2, 60, n).astype(np.uint16)
    return XcpDaqBatch(T0_NS + np.arange(n, dtype=np.int64) * 1_000_003, np.arange(n, dtype=np.int64) * 10_000,
                       (np.arange(n) % 2).astype(np.uint16), length,
                       rng.integers(0, 256, int(length.sum()), dtype=np.uint8))


def assert_frames_equal(got: FrameBatch, want: FrameBatch) -> None:
    for name in ("timestamp_ns", "channel", "arbitration_id", "flags", "dlc", "data"):
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape, (name, a.dtype, a.shape, b.dtype, b.shape)
        mismatches = np.flatnonzero((a != b).reshape(len(a), -1).any(axis=1)) if a.size else []
        assert len(mismatches) == 0, f"{name} differs in {len(mismatches)} frames, first at {mismatches[0]}"


def assert_signals_equal(got: dict[str, SignalBatch], want: dict[str, SignalBatch]) -> None:
    assert sorted(got) == sorted(want)
    for raster, batch in want.items():
        assert got[raster].names == batch.names
        assert got[raster].units == batch.units
        np.testing.assert_array_equal(got[raster].timestamp_ns, batch.timestamp_ns)
        np.testing.assert_array_equal(got[raster].values, batch.values)


def write_all(writer, batch: FrameBatch, sigs: dict[str, SignalBatch], step: int) -> None:
    """Frames and samples in slices of ``step`` frames, as a recorder hands them over."""
    n_slices = max(1, -(-len(batch) // step))
    for k in range(n_slices):
        writer.write_frames(batch.take(slice(k * step, (k + 1) * step)))
        for s in sigs.values():
            rows = slice(k * len(s) // n_slices, (k + 1) * len(s) // n_slices)
            writer.write_signals(SignalBatch(s.raster, s.names, s.timestamp_ns[rows], s.values[rows], s.units))
