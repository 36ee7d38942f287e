"""Per-raster bookkeeping of an XCP recording: samples, losses, period and delivery jitter.

The ECU period (differences of ECU timestamps) says how regular the ECU's event
is; the arrival period (differences of receive times) and the delivery delay
(receive time minus the mapped ECU time) say what the transport added. Losses
are counted from ECU-timestamp gaps larger than 1.5 event cycles, which works on
every transport (XCP on CAN has no packet counter). Where the XCP on Ethernet packet counter shows
that every DTO came (``packet_counter.py``), the samples of such a gap were never sent: the ECU skipped
or ran late on those cycles (a task that slept too long), which ``not_sent`` counts among ``lost``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

MAX_KEPT = 1_000_000  # delivery delays kept for percentiles


@dataclass
class _Running:
    """Count, mean, spread and range of a stream of numbers, without keeping them."""

    n: int = 0
    total: float = 0.0
    squares: float = 0.0
    low: float = np.inf
    high: float = -np.inf

    def add(self, values: np.ndarray) -> None:
        if len(values) == 0:
            return
        values = values.astype(np.float64)
        self.n += len(values)
        self.total += float(values.sum())
        self.squares += float((values * values).sum())
        self.low = min(self.low, float(values.min()))
        self.high = max(self.high, float(values.max()))

    def summary_ms(self) -> dict[str, float] | None:
        if self.n == 0:
            return None
        mean = self.total / self.n
        std = np.sqrt(max(self.squares / self.n - mean * mean, 0.0))
        return {"mean": mean / 1e6, "std": std / 1e6, "min": self.low / 1e6, "max": self.high / 1e6}


@dataclass
class RasterStats:
    cycle_ns: int  # the event's cycle in ECU time; 0 = not cyclic
    samples: int = 0
    lost: int = 0
    not_sent: int = 0  # of ``lost``: samples the ECU never sent (the packet counter shows no DTO missing)
    non_monotonic: int = 0
    ecu_period: _Running = field(default_factory=_Running)
    arrival_period: _Running = field(default_factory=_Running)
    _delays: list[np.ndarray] = field(default_factory=list)
    _kept: int = 0
    _last_ecu: int | None = None
    _last_host: int | None = None

    def new_connection(self) -> None:
        """ECU time restarts after a reconnect: periods are not measured across the gap."""
        self._last_ecu = self._last_host = None

    def add(self, ecu_ns: np.ndarray, host_ns: np.ndarray, delays_ns: np.ndarray) -> list[tuple[int, int]]:
        """Account one batch; returns (index in batch, samples lost just before it) per gap."""
        self.samples += len(ecu_ns)
        ecu = ecu_ns if self._last_ecu is None else np.concatenate([[self._last_ecu], ecu_ns])
        host = host_ns if self._last_host is None else np.concatenate([[self._last_host], host_ns])
        d_ecu, d_host = np.diff(ecu), np.diff(host)
        self.non_monotonic += int(np.count_nonzero(d_ecu <= 0))
        self.ecu_period.add(d_ecu)
        self.arrival_period.add(d_host)
        if self._kept < MAX_KEPT:
            self._delays.append(delays_ns[:MAX_KEPT - self._kept])
            self._kept += len(self._delays[-1])
        self._last_ecu, self._last_host = int(ecu_ns[-1]), int(host_ns[-1])
        gaps = []
        if self.cycle_ns:
            steps = np.rint(d_ecu / self.cycle_ns).astype(np.int64)
            offset = 0 if len(ecu) == len(ecu_ns) else -1  # index in this batch of the sample after the gap
            for position in np.flatnonzero(steps > 1):
                missing = int(steps[position] - 1)
                self.lost += missing
                gaps.append((int(position) + 1 + offset, missing))
        return gaps

    def never_sent(self, gaps: list[tuple[int, int]]) -> None:
        """The samples ``add`` counted lost in ``gaps`` were never sent (the packet counter says no DTO is missing)."""
        self.not_sent += sum(m for _, m in gaps)

    def summary(self) -> dict[str, object]:
        delays = np.concatenate(self._delays) if self._delays else np.empty(0)
        delay = None
        if len(delays):
            p50, p99 = np.percentile(delays, [50, 99]) / 1e6
            delay = {"p50": float(p50), "p99": float(p99), "max": float(delays.max() / 1e6)}
        return {
            "samples": self.samples, "lost": self.lost, "not_sent": self.not_sent,
            "ecu_non_monotonic": self.non_monotonic,
            "ecu_period_ms": self.ecu_period.summary_ms(), "arrival_period_ms": self.arrival_period.summary_ms(),
            "delivery_delay_ms": delay,
        }
