"""Properties of the applied ECU -> recorder clock map, for a slave that packs ~90 samples into one
packet every ~100 ms (as an independent XCP-on-Ethernet slave does), with lost packets, delivery
jitter and up to 100 ppm of crystal drift, fed flush by flush as XcpSource feeds it."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, Phase, example, given, settings
from hypothesis import strategies as st

from daq.sources.xcp.clock_map import SLEW, ClockMap

T0 = 1_797_000_000_000_000_000  # recorder clock, Unix epoch ns
SECONDS = 8
FLUSH_NS = 100_000_000  # XcpSource's flush interval


def bursty_run(seed: int, period_ns: int, drift_ppm: float, loss: float, jitter_ns: int):
    """(ECU times, receive times, send times on the recorder clock) of every sample that arrived."""
    rng = np.random.default_rng(seed)
    ecu = np.arange(0, SECONDS * 1_000_000_000, period_ns, dtype=np.int64) + 3_000_000_000  # the ECU's clock
    sent = T0 + ((ecu - ecu[0]) * (1 + drift_ppm * 1e-6)).astype(np.int64)  # the sample's moment, recorder clock
    packet_every = int(rng.integers(95_000_000, 105_000_000))
    packet = (sent - T0) // packet_every  # samples gathered until the packet leaves
    leaves = T0 + (packet + 1) * packet_every
    delay = 200_000 + rng.exponential(jitter_ns, packet.max() + 1).astype(np.int64)  # per packet, >= 0.2 ms
    arrived = rng.random(packet.max() + 1) >= loss
    arrived[:3] = True
    keep = arrived[packet]
    return ecu[keep], (leaves + delay[packet])[keep], sent[keep]


def feed(clock: ClockMap, ecu: np.ndarray, host: np.ndarray, drift_ppm: float | None = None) -> np.ndarray:
    """Add and map flush by flush; the mapped time of every sample, in arrival order. With ``drift_ppm``,
    a GET_DAQ_CLOCK read joins the first flush's pairs and then one flush a second, as XcpSource polls it:
    the slave reads its clock 0.05 ms after the flush's last packet, the answer is back 0.15 ms later."""
    mapped = np.empty_like(ecu)
    flush = (host - host[0]) // FLUSH_NS
    edges = np.flatnonzero(np.diff(flush, prepend=-1, append=flush[-1] + 1))
    due = 0
    for start, stop in zip(edges[:-1], edges[1:]):
        add_ecu, add_host = ecu[start:stop], host[start:stop]
        if drift_ppm is not None and host[start] >= due:
            due = host[start] + 1_000_000_000
            read_at = host[stop - 1] + 50_000  # the moment the slave read its clock, on the recorder's clock
            add_ecu = np.append(add_ecu, ecu[0] + int((read_at - T0) / (1 + drift_ppm * 1e-6)))
            add_host = np.append(add_host, read_at + 150_000)
        clock.add(add_ecu, add_host)
        mapped[start:stop] = clock.map(ecu[start:stop])
    return mapped


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=[Phase.explicit, Phase.reuse, Phase.generate])  # shrinking a 7,000-sample run takes minutes
@given(seed=st.integers(0, 2**32 - 1), period_us=st.integers(1_050, 1_170), drift_ppm=st.floats(-100, 100),
       loss=st.sampled_from([0.0, 0.05, 0.2]), jitter_us=st.sampled_from([50, 500, 3_000]))
@example(seed=397, period_us=1_060, drift_ppm=-2.00001, loss=0.05, jitter_us=3_000)  # a late first flush, CI 43
def test_no_step_back_and_no_step_beyond_the_period(seed, period_us, drift_ppm, loss, jitter_us) -> None:
    period = period_us * 1_000
    ecu, host, sent = bursty_run(seed, period, drift_ppm, loss, jitter_us * 1_000)
    assert np.all(np.diff(host) >= 0) and 85 <= 100_000_000 // period <= 95  # ~90 samples per packet
    clock = ClockMap()
    mapped = feed(clock, ecu, host)
    step = np.diff(mapped)
    assert step.min() > 0  # never back, never equal, lost packets included
    settled = ecu[1:] - ecu[0] > 1_000_000_000
    ecu_step = np.diff(ecu)[settled] * (1 + drift_ppm * 1e-6)
    assert np.max(np.abs(step[settled] - ecu_step)) < 1_000_000  # within 1 ms of the ECU's own period
    # the map sits at the fastest delivery (0.2 ms), not the packing delay (up to 100 ms), and follows the drift
    # within the first flush's fastest delivery beyond that, slewed off at SLEW (0.1 %: 1 ms a second) once a
    # faster one comes (1 ms), the newest sample's wait for its packet (up to one ECU period: the fastest delivery
    # seen is that of a sample that waited less) and the delivery jitter. The first flush's excess is what it is:
    # with 3 ms of exponential jitter every packet of it may be 9 ms late (seed 397), and the map cannot know.
    first_excess = int((host - sent)[host < host[0] + FLUSH_NS].min()) - 200_000
    left = np.maximum(first_excess - SLEW * (sent - sent[0]), 0)[1:][settled]
    error = (mapped - sent)[1:][settled] - 200_000
    assert np.all(np.abs(error) < left + 1_000_000 + period + 2 * jitter_us * 1_000), np.abs(error).max()
    # the lag between a packet's newest sample and its departure beats between 0 and one ECU period: over a
    # few seconds that is indistinguishable from drift, so the reported error is an estimate, not a bound
    assert 0 < clock.mapping_error_ns < 10_000_000 + 4 * jitter_us * 1_000


def test_a_refit_is_joined_without_a_step() -> None:
    """The line moves by 3 ms at once (a faster delivery found): the map slews, at most 0.1 % per sample."""
    ecu = np.arange(0, 4_000) * 1_000_000
    host = T0 + ecu + 5_000_000
    clock = ClockMap()
    clock.add(ecu[:2_000], host[:2_000])
    before = clock.map(ecu[:2_000])
    clock.add(ecu[2_000:], host[2_000:] - 3_000_000)  # the same clock, delivered 3 ms faster from now on
    after = clock.map(ecu[2_000:])
    steps = np.diff(np.concatenate([before, after]))
    assert steps.min() > 0 and np.abs(steps - 1_000_000).max() < 2_000  # the slew (0.1 %) and the refit's tilt
    assert abs(after[-1] - (host[-1] - 3_000_000)) < 1_500_000  # 2 s at 0.1 %: at least half the way to the new line


def test_daq_clock_reads_put_a_bursty_slave_on_its_own_clock_from_the_start() -> None:
    """~90 samples per packet every ~100 ms: without GET_DAQ_CLOCK the first seconds' map sits up to ~1.5 ms
    off the slave's clock (the first packets' delay, slewed off at 0.1 %); with a read once a second it is
    within the read's round trip (0.2 ms) plus the slew's lag, from the first packet on."""
    for seed in range(5):
        ecu, host, sent = bursty_run(seed, 1_100_000, 60.0, 0.05, 500_000)
        without = np.abs(feed(ClockMap(), ecu, host) - sent)[10:]
        mapped = feed(ClockMap(), ecu, host, drift_ppm=60.0)
        assert np.diff(mapped).min() > 0
        with_reads = np.abs(mapped - sent)[10:]
        assert with_reads.max() < 400_000 and with_reads.max() < without.max() / 2, seed
