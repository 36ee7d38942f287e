"""An adapter that stamps frames on its own clock (gs_usb, cantact, systec, canalystii, etas): its stamps
put on the recorder's clock, across the wrap of a 32-bit microsecond counter and with its drift, so CAN
frames and XCP samples share one time axis (daq/sources/can/interface_clock.py)."""

from __future__ import annotations

import threading
import time

import can
import numpy as np

from daq.sources.can.bus import BusConfig
from daq.sources.can.interface_clock import HOST, INTERFACE, INTERFACE_CLOCK, InterfaceClock
from daq.sources.can.rx_python_can import PythonCanReceiver

WRAP_NS = 2**32 * 1_000  # gs_usb's and cantact's microsecond counter
HOST0 = 1_798_000_000 * 10**9


def _reads(clock: InterfaceClock, stamps: np.ndarray, read: np.ndarray, seed: int = 1) -> np.ndarray:
    """The stamps handed over in reads of 1-60 frames, each read at the time its last frame arrived."""
    rng, out, k = np.random.default_rng(seed), [], 0
    while k < stamps.size:
        n = int(rng.integers(1, 60))
        out.append(clock.on_host_clock(stamps[k:k + n], np.full(min(n, stamps.size - k), read[k:k + n].max())))
        k += n
    return np.concatenate(out)


def test_a_wrapping_drifting_adapter_clock_lands_on_the_host_clock_to_a_millisecond():
    rng = np.random.default_rng(7)
    arrival = HOST0 + np.cumsum(rng.uniform(0.5e6, 1.5e6, 200_000)).astype(np.int64)  # 200 s, ~1 kHz
    adapter = (4_200 * 10**9 + (arrival - HOST0) * (1 + 80e-6)).astype(np.int64) % WRAP_NS  # wraps at 95 s
    read = arrival + 50_000 + rng.exponential(0.3e6, arrival.size).astype(np.int64)  # USB and scheduling
    clock = InterfaceClock()
    mapped = _reads(clock, adapter, read)
    assert clock.kind == INTERFACE_CLOCK
    error_ms = (mapped - arrival) / 1e6
    # within 2 ms after each frame's arrival, and never more than half a millisecond before it (the map is
    # refitted once a second and runs on at its fitted rate in between)
    assert -0.5 < error_ms.min() and error_ms.max() < 2.0
    assert np.all(np.diff(mapped) > 0)  # no step back at the wrap, no jump
    wrap = int(np.argmax(np.diff(adapter) < 0))
    spacing = np.diff(mapped[wrap - 5:wrap + 5]) / np.diff(arrival[wrap - 5:wrap + 5])
    np.testing.assert_allclose(spacing, 1.0, atol=0.01)  # the frames across the wrap as far apart as they were


def test_stamps_on_the_host_clock_are_kept_and_no_stamps_take_the_read_time():
    arrival = HOST0 + np.arange(100, dtype=np.int64) * 1_000_000
    kept = InterfaceClock()
    np.testing.assert_array_equal(kept.on_host_clock(arrival, arrival + 2_000_000), arrival)
    assert kept.kind == INTERFACE
    unstamped = InterfaceClock()
    np.testing.assert_array_equal(unstamped.on_host_clock(np.zeros(100, np.int64), arrival + 5), arrival + 5)
    assert unstamped.kind == HOST


def test_a_real_bus_with_an_adapter_clock_records_on_the_recorders_clock():
    """python-can's virtual bus keeping the sender's stamps: an adapter 1.5 s before its counter wraps."""
    channel = f"adapter-clock-{time.monotonic_ns()}"
    receiver = PythonCanReceiver(BusConfig("virtual", channel, {}), 0)
    sender = can.Bus(interface="virtual", channel=channel, preserve_timestamps=True)
    sent: list[int] = []
    start = time.time_ns()

    def send() -> None:
        for k in range(1_500):
            now = time.time_ns()
            adapter_s = ((WRAP_NS - 1_500_000_000 + (now - start)) % WRAP_NS) / 1e9
            sender.send(can.Message(arbitration_id=0x100, data=k.to_bytes(2, "little"), timestamp=adapter_s))
            sent.append(now)
            time.sleep(0.002)

    thread = threading.Thread(target=send)
    thread.start()
    batches = []
    try:
        while thread.is_alive() or sum(len(b) for b in batches) < 1_500:
            batch = receiver.read(0.05)
            if batch is not None:
                batches.append(batch)
            elif not thread.is_alive():
                break
    finally:
        thread.join()
        sender.shutdown()
        receiver.close()
    stamps = np.concatenate([b.timestamp_ns for b in batches])
    assert stamps.size == 1_500 and receiver.timestamps == INTERFACE_CLOCK
    assert np.all(np.diff(stamps) > 0)
    # each frame on the recorder's clock (its own stamps lie 56 years back), within a second of when it was
    # sent however late a busy machine reads the first frames, and ~3 s of sending span ~3 s, not 4,295 s back
    assert np.abs(stamps - np.array(sent)).max() < 1_000_000_000
    assert abs((stamps[-1] - stamps[0]) - (sent[-1] - sent[0])) < 50_000_000
