"""ECU time -> recorder time, so XCP samples and CAN frames share one time axis.

A DTO reaches the recorder after the ECU stamped it: receive time = offset +
rate * ECU time + delay, delay >= 0. ``rate`` covers crystal drift and a simulator
running N times real time (rate = 1/N). Delays come in bursts (a busy host, a
late simulator tick), which bias a plain least-squares line. The fit is the usual
one for one-way delay with skew: a minimum filter (the earliest arrival of every
BIN consecutive pairs), a least-squares slope through those minima with the bins
that were late all through (residual above median + 3 MAD) dropped, and the offset
of the line under every pair. The mapped time is thus the ECU time as seen with
the fastest delivery. The slope rests on every clean bin, not on two extreme
points as a lower-hull fit's does, so delay noise is averaged, not extrapolated.
"""

from __future__ import annotations

import numpy as np

WINDOW = 20_000  # pairs kept for the fit: 200 s of a 10 ms raster
BIN = 16  # pairs per minimum: 160 ms of a 10 ms raster at 1x


def envelope_fit(x: np.ndarray, y: np.ndarray, rate: float) -> tuple[float, float]:
    """(rate, offset) of the line under all points along their earliest arrivals.

    With fewer than four bins ``rate`` is kept and only the offset is fitted.
    """
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    usable = len(x) // BIN * BIN
    if usable >= 4 * BIN:
        residual = (y[:usable] - rate * x[:usable]).reshape(-1, BIN)
        pick = np.arange(0, usable, BIN) + residual.argmin(axis=1)
        bx, by = x[pick], y[pick]
        keep = np.ones(len(bx), bool)
        for _ in range(5):  # drop the bins that were late all through, refit, until stable
            slope, intercept = np.polyfit(bx[keep], by[keep], 1)
            r = by - (slope * bx + intercept)
            median = np.median(r[keep])
            mad = np.median(np.abs(r[keep] - median)) or 1.0
            again = r <= median + 3 * mad
            if again.sum() < 4 or np.array_equal(again, keep):
                break
            keep = again
        rate = float(slope)
    return rate, float(np.min(y - rate * x))


TRUST_SPAN_NS = 1e9  # receive times spanning less than 1 s may be one burst: rate held near nominal
TOLERANCE = 0.01  # 10,000 ppm: far more than a crystal drifts, far less than a burst can fake


class ClockMap:
    """``nominal_rate`` is 1 / the ECU's speed-up (1 for a real ECU, 0.1 for a simulator at
    10x). A busy host may read a backlog of DTOs at once, and the hull of that burst is
    flat (rate ~0): until the receive times span TRUST_SPAN_NS the rate stays within
    TOLERANCE of nominal; from then on the fit alone decides (``trusted``)."""

    def __init__(self, nominal_rate: float = 1.0) -> None:
        self.nominal_rate = nominal_rate
        self.trusted = False
        self.rate = nominal_rate
        self.offset_ns = 0.0
        self._ecu = np.empty(0, np.int64)
        self._host = np.empty(0, np.int64)
        self._origin: tuple[int, int] | None = None  # keeps the float fit well conditioned

    def add(self, ecu_ns: np.ndarray, host_ns: np.ndarray) -> None:
        """New (ECU time, receive time) pairs; refits rate and offset."""
        if len(ecu_ns) == 0:
            return
        if self._origin is None:
            self._origin = (int(ecu_ns[0]), int(host_ns[0]))
        self._ecu = np.concatenate([self._ecu, np.asarray(ecu_ns, np.int64)])[-WINDOW:]
        self._host = np.concatenate([self._host, np.asarray(host_ns, np.int64)])[-WINDOW:]
        x = (self._ecu - self._origin[0]).astype(np.float64)
        y = (self._host - self._origin[1]).astype(np.float64)
        rate, offset = envelope_fit(x, y, self.rate)
        self.trusted = self.trusted or y.max() - y.min() >= TRUST_SPAN_NS
        if not self.trusted:
            rate = min(max(rate, self.nominal_rate * (1 - TOLERANCE)), self.nominal_rate * (1 + TOLERANCE))
            offset = float(np.min(y - rate * x))
        self.rate, self.offset_ns = rate, offset

    def map(self, ecu_ns: np.ndarray) -> np.ndarray:
        """Recorder-clock times (Unix epoch ns) of ECU times."""
        if self._origin is None:
            raise RuntimeError("ClockMap.map before any pair was added")
        x = (np.asarray(ecu_ns, np.int64) - self._origin[0]).astype(np.float64)
        return self._origin[1] + np.round(self.offset_ns + self.rate * x).astype(np.int64)  # int add: epoch ns > 2**53

    def residuals_ns(self, ecu_ns: np.ndarray, host_ns: np.ndarray) -> np.ndarray:
        """Receive time minus mapped time: the delivery jitter above the fastest delivery."""
        return np.asarray(host_ns, np.int64) - self.map(ecu_ns)
