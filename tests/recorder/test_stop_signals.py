"""A stop signal always stops: the handler never waits on a lock the interrupted main thread holds."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

from tests.helpers.paths import REPO

from coldphase.stop_signals import SignalStop

# The main thread does nothing but Event.wait, as the recorder's tick loop does, so most
# signals land while it holds the event's lock: the case that hung ``daq record`` once.
WAITER = textwrap.dedent("""
    import signal
    from coldphase.stop_signals import SignalStop
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # what is back after the block: the late signals do nothing
    with SignalStop([signal.SIGTERM]) as stop:
        print("ready", flush=True)
        while not stop.event.wait(0.00001):
            pass
    print(stop.stopped_by[0], flush=True)
""")


def test_a_storm_of_signals_on_a_waiting_main_thread_stops_it() -> None:
    child = subprocess.Popen([sys.executable, "-c", WAITER], stdout=subprocess.PIPE, text=True, cwd=REPO)
    assert child.stdout.readline().strip() == "ready"
    deadline = time.monotonic() + 60
    sent = 0
    while child.poll() is None and time.monotonic() < deadline:
        child.send_signal(signal.SIGTERM)
        sent += 1
        time.sleep(0.0005)
    if child.poll() is None:
        child.kill()
    out = child.communicate(timeout=30)[0]
    assert child.returncode == 0 and out.strip() == "SIGTERM", f"after {sent} signals: {child.returncode} {out!r}"


def test_the_previous_handlers_are_back_after_the_block() -> None:
    before = signal.getsignal(signal.SIGHUP)
    with SignalStop([signal.SIGHUP]) as stop:
        assert signal.getsignal(signal.SIGHUP) == stop._handle
        signal.raise_signal(signal.SIGHUP)
        assert stop.event.wait(10) and stop.stopped_by == ["SIGHUP"]
    assert signal.getsignal(signal.SIGHUP) == before
