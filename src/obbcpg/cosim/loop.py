"""The master's stepping loop in Python, over a `plan.Plan` (the C kernel, `kernel.Stepper`,
runs the same operations in the same order with the same interface: `steps`, `record`,
`fill`).

Its records copy the stores whole (one copy per type per recorded row), the recorded
columns picked out of the copies at the end (`fill`).
"""

from __future__ import annotations

import numpy as np

from .interrupts import Deferred
from .plan import Plan
from .recorder import Result


class CallRefused(Exception):
    """An FMI call returned discard, error, fatal or a status outside the standard's set (the
    master turns it into CoSimulationError);
    `point`: the communication point of the step it refused, None before the first step."""

    def __init__(self, instance: str, function: str, status: int, point: int | None = None):
        super().__init__(instance, function, status)
        self.instance, self.function, self.status, self.point = instance, function, status, point


def check(status: int, instance: str, fn) -> None:
    """CallRefused when `status` (of FMI function `fn` of `instance`) is neither OK (0) nor Warning (1)."""
    if not 0 <= status <= 1:
        raise CallRefused(instance, getattr(fn, "__name__", "FMI call"), status)


class PythonLoop:
    """Communication steps in Python, recording into `result` every `every` points; with
    `interrupts` (an entered interrupts.Deferred) a noted Ctrl-C or SIGTERM is raised before
    the next step (a step's work is bounded: core.timing.MAX_WORK_PER_STEP)."""

    def __init__(self, plan: Plan, result: Result, start: float, h: float, every: int,
                 interrupts: Deferred | None = None):
        self.plan, self.result = plan, result
        self.start, self.h, self.every = start, h, every
        self.interrupts = interrupts if interrupts is not None else Deferred()
        rows = result.values.shape[0]
        self.copies = [np.zeros((rows, len(recorded.store))) for recorded in plan.recorded]

    def record(self, row: int) -> None:
        """Record the stores as row `row`."""
        for recorded, copies in zip(self.plan.recorded, self.copies):
            copies[row] = recorded.store
        self.result.rows = row + 1

    def fill(self) -> None:
        """The recorded columns of the rows so far, from the copies of the stores."""
        rows = self.result.rows
        for recorded, copies in zip(self.plan.recorded, self.copies):
            self.result.values[:rows, recorded.columns] = copies[:rows][:, recorded.slots]

    def steps(self, n0: int, n1: int, skip_sets: bool) -> None:
        """Communication steps n0 .. n1-1 (no sets if `skip_sets`: the first step without an
        initial exchange), recording after each step that ends on a recorded point."""
        start, h, every = self.start, self.h, self.every
        take, record, interrupts = np.take, self.record, self.interrupts
        phases = [(() if skip_sets else phase.sets, phase.slaves) for phase in self.plan.phases]
        n = n0
        try:
            for n in range(n0, n1):
                if interrupts.noted:
                    raise KeyboardInterrupt
                t = start + n * h
                for sets, slaves in phases:
                    for put in sets:
                        if put.gather is not None:
                            take(put.gather.store, put.gather.index, out=put.gather.out)
                        values = bytes(put.buffer)
                        if values != put.last:  # an input keeps its value until set: set only a change
                            status = put.fn(*put.args)
                            if not 0 <= status <= 1:
                                raise CallRefused(put.instance, put.fn.__name__, status)
                            put.last = values
                    for slave in slaves:
                        status = slave.do_step(t, h)
                        if not 0 <= status <= 1:
                            raise CallRefused(slave.name, slave.step_name, status)
                        for get in slave.gets:
                            status = get.fn(*get.args)
                            if not 0 <= status <= 1:
                                raise CallRefused(get.instance, get.fn.__name__, status)
                if (n + 1) % every == 0:
                    record((n + 1) // every)
        except CallRefused as refused:
            refused.point = n
            raise
