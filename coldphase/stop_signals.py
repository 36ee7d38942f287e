"""Signals (Ctrl-C, SIGTERM, SIGHUP) that ask a long-running command to stop, without a deadlock.

A Python signal handler runs in the main thread between two bytecodes. When that thread is
inside ``threading.Event.wait`` it may hold the event's lock at that moment, and a handler
calling ``event.set()`` then waits for that lock forever: ``daq record`` once hung this way
on a test's Ctrl-C in CI. Here the handler only writes a byte to a non-blocking pipe; a
small thread reads it and sets the event from outside the main thread.
"""

from __future__ import annotations

import os
import signal
import threading
from types import FrameType, TracebackType
from typing import Any, Iterable


class SignalStop:
    """``with SignalStop(numbers) as stop:`` sets ``stop.event`` on the first of ``numbers``;
    ``stop.stopped_by`` names it. The previous handlers are back after the block."""

    def __init__(self, numbers: Iterable[int]) -> None:
        self.numbers = tuple(numbers)
        self.event = threading.Event()
        self.stopped_by: list[str] = []
        self._previous: dict[int, Any] = {}
        self._read_fd = self._write_fd = -1

    def __enter__(self) -> "SignalStop":
        if threading.current_thread() is not threading.main_thread():
            return self  # signals reach only the main thread: a caller elsewhere stops by the event
        self._read_fd, self._write_fd = os.pipe()
        if hasattr(os, "set_blocking"):  # Windows' Python before 3.12 has none: one byte never fills a pipe
            os.set_blocking(self._write_fd, False)  # a storm of signals must never block the handler
        threading.Thread(target=self._relay, name="stop-signal", daemon=True).start()
        for number in self.numbers:
            self._previous[number] = signal.signal(number, self._handle)
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 tb: TracebackType | None) -> None:
        for number, previous in self._previous.items():
            signal.signal(number, previous)
        self._previous.clear()
        if self._write_fd >= 0:
            os.close(self._write_fd)  # the relay reads end-of-file and ends
            self._write_fd = -1

    def _handle(self, number: int, _frame: FrameType | None) -> None:
        if not self.stopped_by:
            self.stopped_by.append(signal.Signals(number).name)
        try:
            os.write(self._write_fd, b"\0")
        except OSError:  # the pipe is full: the relay has the first byte already
            pass

    def _relay(self) -> None:
        try:
            if os.read(self._read_fd, 1):
                self.event.set()
        finally:
            os.close(self._read_fd)
