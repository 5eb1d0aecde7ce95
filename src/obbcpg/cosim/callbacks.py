"""Where an FMU's log messages go: one sink type for FMI 2 and FMI 3.

A log sink is called as sink(instance, status, category, message), all text: the status by
its FMI name (`STATUS`). FMI 2 delivers messages through the callbacks an instance is
instantiated with (`fmi2_callbacks`), FMI 3 through the logMessage function of its
instantiation (`fmi3_logger`); both decode the FMU's bytes and name the status.
"""

from __future__ import annotations

import ctypes
import sys
from typing import Callable

#: FMI 2.0 (and 3.0, which has no pending) status codes, by value.
STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")

#: A log sink: (instance, status name, category, message).
LogSink = Callable[[str, str, str, str], None]


def status_name(status: int) -> str:
    """The FMI name of status code `status` (its number for an unknown code)."""
    return STATUS[status] if 0 <= status < len(STATUS) else str(status)


def print_log(instance: str, status: str, category: str, message: str) -> None:
    """The default log sink: one line on stderr, `[instance] status: message`."""
    print(f"[{instance}] {status}: {message}", file=sys.stderr)


def fmi2_callbacks(sink: LogSink):
    """fmi2CallbackFunctions whose logger calls sink(instance, status, category, message)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    def logger(env, instance, status, category, message):
        sink(_text(instance), status_name(status), _text(category), _text(message))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(callbacks))  # formats the variadic message in C
    return callbacks


def fmi3_logger(sink: LogSink | None, instance: str):
    """The logMessage(environment, status, category, message) of an FMI 3 instance named
    `instance`: its messages go to `sink` (none when it is None)."""

    def log(environment, status, category, message):
        if sink is not None:
            sink(instance, status_name(status), _text(category), _text(message))
    return log


class MessageLog:
    """A run's log sink: keeps every message as (instance, status, message) in `messages` and
    passes it on to `sink` (when not None), whose failure never reaches the FMU that logs."""

    def __init__(self, sink: LogSink | None):
        self.sink = sink
        self.messages: list[tuple[str, str, str]] = []

    def __call__(self, instance: str, status: str, category: str, message: str) -> None:
        self.messages.append((instance, status, message))
        if self.sink is not None:
            try:
                self.sink(instance, status, category, message)
            except Exception:  # a failing sink must not break the FMU call that logs
                pass


def _text(raw) -> str:
    return raw.decode("utf-8", "replace") if raw else ""
