"""Ctrl-C and SIGTERM around FMI calls.

Ctrl-C must not raise inside an FMU's Python code (pythonfmu turns it into a fatal error
that corrupts the interpreter): while FMUs are loaded or stepped, SIGINT and SIGTERM are
only noted (`Deferred`), and the master raises KeyboardInterrupt between FMI calls
(`Deferred.check`). While FMUs are loaded and not in such a stretch, SIGTERM raises
KeyboardInterrupt as Ctrl-C does (`SigtermAsInterrupt`), so the instances are freed and
their folder removed. Signal handlers can be set in the main thread only: elsewhere both
change nothing (and no signal is noted).
"""

from __future__ import annotations

import signal
import threading

#: Signals treated as Ctrl-C: noted during FMI calls, raised between them.
INTERRUPTS = (signal.SIGINT, signal.SIGTERM)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


class Deferred:
    """A context manager: inside it SIGINT and SIGTERM set `noted` instead of raising; the
    handlers before it are restored on leaving."""

    def __init__(self):
        self.noted = False
        self._previous: list = []

    def __enter__(self) -> "Deferred":
        self.noted = False
        if _main_thread():
            self._previous = [(number, signal.signal(number, self._note)) for number in INTERRUPTS]
        return self

    def __exit__(self, *exc) -> None:
        for number, handler in self._previous:
            signal.signal(number, handler)
        self._previous = []

    def _note(self, signum, frame) -> None:
        self.noted = True

    def check(self) -> None:
        """KeyboardInterrupt when a signal was noted."""
        if self.noted:
            raise KeyboardInterrupt


class SigtermAsInterrupt:
    """SIGTERM raises KeyboardInterrupt from `set()` until `restore()` (which puts back the
    handler before; calling it again does nothing)."""

    def __init__(self):
        self._previous = None

    def set(self) -> None:
        if _main_thread():
            self._previous = signal.signal(signal.SIGTERM, _raise_interrupt)

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)
            self._previous = None


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt
