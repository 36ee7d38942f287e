"""ECU time -> recorder time: drift, speed-up and one-sided delivery delays."""

from __future__ import annotations

import numpy as np

from daq.sources.xcp.clock_map import ClockMap

T0 = 1_797_000_000_000_000_000  # recorder clock, Unix epoch ns


def test_fit_recovers_rate_and_offset_under_one_sided_jitter() -> None:
    rng = np.random.default_rng(1)
    ecu = np.arange(0, 60_000) * 10_000_000  # 10 min of a 10 ms raster, ECU ns
    true_rate = 0.1 * (1 + 50e-6)  # 10x speed-up, crystal 50 ppm fast
    sent = T0 + (true_rate * ecu).astype(np.int64)
    delay = 80_000 + rng.exponential(300_000, len(ecu)).astype(np.int64)  # >= 80 us, mostly < 1 ms
    clock = ClockMap(nominal_rate=0.1)  # as the source gives it: 1 / --time-scale
    for start in range(0, len(ecu), 100):  # fed batch by batch as the source does
        clock.add(ecu[start:start + 100], (sent + delay)[start:start + 100])
    assert abs(clock.rate / true_rate - 1) < 2e-6
    error = clock.map(ecu[-20_000:]) - sent[-20_000:]  # the fit window
    assert error.min() > 60_000 and error.max() < 110_000  # the minimum delivery delay, not the mean


def test_single_pair_uses_the_nominal_rate() -> None:
    clock = ClockMap(nominal_rate=0.5)
    clock.add(np.array([1_000]), np.array([T0]))
    assert clock.map(np.array([3_000])).tolist() == [T0 + 1_000]
    assert clock.residuals_ns(np.array([1_000]), np.array([T0 + 7])).tolist() == [7]


def test_a_burst_at_the_start_does_not_flatten_the_clock() -> None:
    """A busy host reads the first 100 DTOs at once, when the last of them was sent: a flat hull."""
    ecu = np.arange(100) * 10_000_000
    clock = ClockMap(nominal_rate=0.1)
    clock.add(ecu, np.full(100, T0 + int(0.1002 * ecu[-1]) + 50_000))
    assert clock.rate == 0.1 and not clock.trusted  # one bin of receive time: the nominal rate is kept, not ~0
    assert np.all(np.diff(clock.map(ecu)) > 0.98e6)  # 10 ms of ECU time ~ 1 ms at 10x
    later = np.arange(100, 2_100) * 10_000_000  # then 2 s of regular arrivals: the fit takes over
    clock.add(later, T0 + (later * 0.1002).astype(np.int64) + 50_000)
    assert clock.trusted and abs(clock.rate / 0.1002 - 1) < 1e-6
    assert np.abs(clock.map(later) - (T0 + (later * 0.1002).astype(np.int64) + 50_000)).max() < 1_000
