"""The co-simulation master: runs a `Scenario` through FMI 2.0 or FMI 3.0 (the FMUs reached
through `adapter.Fmi2Adapter` or `adapter.Fmi3Adapter`, as each instance's FMU declares).

Fixed communication step h; communication point n is at t_n = start + n * h; the
instances are coupled as the scenario's coupling algorithm says (`coupling`: Gauss-Seidel,
Jacobi with or without the initial exchange). Scheduled inputs are set at their
communication point, before the step that starts there.

The lifecycle is here: load (extract, instantiate, start values, initialise), plan once
(`plan`), step -- in Python (`loop`) or, with native FMUs, in C (`kernel`), on the same
buffers and in the same order, from one schedule change, progress point or interrupt
check to the next -- and close. FMU log messages are forwarded with the instance name
(`callbacks`); Ctrl-C and SIGTERM are raised between FMI calls only (`interrupts`).
Every path out -- success, FMU error, Python error, Ctrl-C -- terminates and frees every
instance and removes the extracted FMUs.
"""

from __future__ import annotations

import heapq
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterator

import numpy as np

from . import kernel as _kernel
from . import memory
from .adapter import adapter_for, extract_instance, extraction_folder
from .callbacks import STATUS, LogSink, MessageLog, fmi2_callbacks, print_log, status_name
from .coupling import coupling_of
from .interrupts import Deferred, SigtermAsInterrupt
from .loop import CallRefused, PythonLoop, check
from .plan import Plan, Slave, make_plan
from .recorder import Result
from .system import Scenario

if TYPE_CHECKING:
    from .pool import InstancePool

__all__ = ["CoSimulationError", "LogSink", "Master", "Result", "print_log", "run_scenario"]

#: Communication steps between two looks at a pending Ctrl-C: Python loop, C kernel.
INTERRUPT_CHECK_STEPS = 50
KERNEL_CHECK_STEPS = 500


class CoSimulationError(RuntimeError):
    """An FMU refused a call mid-run. `result` holds the rows recorded before it."""

    def __init__(self, message: str, result: Result):
        super().__init__(message)
        self.result = result


class Master:
    """Loads the FMUs of a scenario into a temporary folder, runs it, always cleans up.

    Use as a context manager; `run()` returns the Result (or raises CoSimulationError, as
    entering does when an FMU refuses its set-up); `result` holds the rows so far after any
    way out of `run()`. `algorithm` and `initial_exchange` override the scenario's.
    `kernel`: step in C (cosim.kernel) when every FMU is native and a C compiler is there
    (None, the default), never (False), or always (True: ValueError when it cannot).
    `pool` (cosim.pool.InstancePool): take the instances from it and give them back after a
    run that ends well, instead of extracting, loading and freeing the FMUs for this run.
    """

    def __init__(self, scenario: Scenario, algorithm: str | None = None, initial_exchange: bool | None = None,
                 log: LogSink | None = print_log, progress: Callable[[float], None] | None = None,
                 kernel: bool | None = None, pool: "InstancePool | None" = None):
        self.scenario = scenario
        self.pool = pool
        self.algorithm = scenario.algorithm if algorithm is None else algorithm
        self.initial_exchange = scenario.initial_exchange if initial_exchange is None else initial_exchange
        self.coupling = coupling_of(self.algorithm, self.initial_exchange)  #: ValueError for an unknown algorithm
        self.log = MessageLog(log)
        self.messages = self.log.messages  #: (instance, status, message) of every FMU message
        self.progress = progress
        self.kernel = kernel
        self.done = False  #: the run ended well (its instances may go back to a pool)
        self.stepper: _kernel.Stepper | PythonLoop | None = None  #: what steps the run, once it runs
        self.result: Result | None = None
        self.tmp: Path | None = None  #: the folder the FMUs are extracted into (None with a pool)
        self.slaves: dict[str, Slave] = {}
        self.interrupts = Deferred()
        self._sigterm = SigtermAsInterrupt()

    # -- set-up and clean-up -----------------------------------------------------------
    def __enter__(self) -> "Master":
        # While the FMUs are loaded SIGTERM is Ctrl-C (interrupts), so the instances are freed,
        # their folder removed, rows kept.
        self._sigterm.set()
        try:
            with self.interrupts:
                self._load()
        except CallRefused as refused:
            error = self._failure(refused)
            self.close()
            raise error from None
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _load(self) -> None:
        s = self.scenario
        if self.pool is None:
            self.tmp = extraction_folder(s.name)
            callbacks = fmi2_callbacks(self.log)
        for name in s.order:
            inst = s.instances[name]
            if self.pool is None:
                extract_instance(s, name, self.tmp / name)
                adapter, kept = adapter_for(inst, self.tmp / name, name, self.log), False
            else:
                adapter, kept = self.pool.take(s, name, self.log)
                callbacks = self.pool.callbacks()
            slave = self.slaves[name] = Slave(name, adapter)
            if not kept:
                self._call(slave, "instantiate", lambda: adapter.instantiate(callbacks))
            slave.component, slave.state = adapter.component, "instantiated"
            slave.do_step = adapter.step_call()
            self._call(slave, "setupExperiment", lambda: adapter.setup_experiment(s.start, s.stop))
            for variable, value in inst.parameters:
                self._call(slave, f"set {variable.name}",
                           lambda v=variable, x=value: adapter.set_start(v.type, v.value_reference, x))
            self._call(slave, "enterInitializationMode", adapter.enter_initialization)
            slave.state = "initialising"
            self._call(slave, "exitInitializationMode", adapter.exit_initialization)
            slave.state = "running"
            self.interrupts.check()

    @staticmethod
    def _call(slave: Slave, what: str, call) -> None:
        """A set-up call; an fmpy failure becomes a CallRefused."""
        from fmpy.fmi1 import FMICallException

        try:
            call()
        except FMICallException as error:
            raise CallRefused(slave.name, what, error.status) from None
        except Exception as error:  # fmpy raises bare Exception when instantiate returns NULL
            raise CallRefused(slave.name, f"{what} ({error})", 3) from None

    def close(self) -> None:
        """Terminate and free every instance (or give them back to the pool after a run that
        ended well; an instance that returned fatal is left alone, its library loaded), then
        remove the extracted FMUs. Never raises."""
        slaves = list(self.slaves.values())
        if self.pool is not None and self.done and all(x.state == "running" for x in slaves):
            for slave in slaves:
                self.pool.give(self.scenario.instances[slave.name], slave.name, slave.adapter)
            slaves = []
        for slave in reversed(slaves):
            if slave.state == "fatal":
                continue  # FMI: after fatal no function of the FMU may be called, not even FreeInstance
            if slave.state in ("running", "initialising"):
                try:
                    slave.adapter.terminate()
                except Exception:  # noqa: BLE001 -- tear-down goes on
                    pass
            slave.adapter.free()
            slave.state = "freed"
        self.slaves = {}
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None
        self._sigterm.restore()

    # -- running -------------------------------------------------------------------------
    def run(self) -> Result:
        """Run from start to stop. Raises CoSimulationError (with the partial Result) when an FMU fails,
        ValueError before the first step when the record does not fit in the memory available."""
        s = self.scenario
        plan = make_plan(s, self.slaves, self.coupling)
        names = tuple(v.path for v in s.record)
        copied = sum(len(recorded.store) for recorded in plan.recorded)  # per row, by the Python loop
        memory.check(8 * s.rows * (2 + len(names) + copied), f"{s.path}: the record, {s.rows} rows of {len(names)} "
                     f"variables (and {copied} values copied per row)", "record fewer variables or a longer "
                     "record.interval")
        # s.time(r * record_every) for every row: start + point * step, the same two roundings
        times = s.start + (np.arange(s.rows, dtype=np.int64) * s.record_every).astype(np.float64) * s.step
        self.result = Result(s, names, tuple(v.type for v in s.record), times, np.zeros((s.rows, len(names))),
                             messages=self.messages, algorithm=self.algorithm)
        self.stepper = stepper = self._stepper(plan)
        every = s.record_every
        check_every = INTERRUPT_CHECK_STEPS if isinstance(stepper, PythonLoop) else KERNEL_CHECK_STEPS
        n = 0
        try:
            with self.interrupts:
                for slave in self.slaves.values():
                    for get in slave.gets:
                        check(get.fn(*get.args), get.instance, get.fn)
                stepper.record(0)
                if not self.coupling.initial_exchange:
                    # No exchange at the start: the first step runs on the inputs' start values.
                    stepper.steps(0, 1, True)
                    n = 1
                for end in self._boundaries(plan, check_every):
                    self.interrupts.check()
                    if end > n:
                        stepper.steps(n, end, False)
                        n = end
                    if end in plan.changes:
                        self._apply(plan, end)
                        if end % every == 0:
                            stepper.record(end // every)  # the row shows the scheduled inputs now in force
                    if self.progress is not None:
                        self.progress(n / s.steps)
                self.interrupts.check()
            self.done = True
        except CallRefused as refused:
            raise self._failure(refused) from None
        finally:
            stepper.fill()
        return self.result

    def _boundaries(self, plan: Plan, check_every: int) -> Iterator[int]:
        """The points the stepping stops at, in order and each once: the schedule's changes, the
        progress points, an interrupt check every `check_every` steps, the end -- made as they
        come (a run of 1e9 steps holds no list of them)."""
        s, last = self.scenario, None
        for end in heapq.merge(sorted(plan.changes), self._progress_points(), range(check_every, s.steps, check_every),
                               (s.steps,)):
            if end != last:
                yield end
                last = end

    def _progress_points(self) -> list[int]:
        if self.progress is None:
            return []
        steps = self.scenario.steps
        return [steps * i // 100 for i in range(1, 100) if steps * i // 100 > 0]

    @staticmethod
    def _apply(plan: Plan, point: int) -> None:
        """Set the scheduled inputs of the change at `point` (one batched call per instance and type)."""
        store = plan.store.np
        for put in plan.changes[point]:
            check(put.fn(*put.args), put.instance, put.fn)
            for kind, index, value in put.slots:
                store[kind][index] = value

    def _stepper(self, plan: Plan) -> "_kernel.Stepper | PythonLoop":
        """The C kernel's stepper for this run, or the Python loop (see `kernel` of Master)."""
        s = self.scenario
        steps = None
        if self.kernel is not False:
            steps = _kernel.library() if _kernel.eligible(list(self.slaves.values())) else None
            if steps is None and self.kernel:
                raise ValueError(f"{s.path}: the C kernel cannot step this run (it needs native FMUs "
                                 f"and a C compiler)")
        if steps is None:
            return PythonLoop(plan, self.result, s.start, s.step, s.record_every, self.interrupts)
        return _kernel.Stepper(steps, plan, self.result, s.start, s.step, s.record_every, self.interrupts)

    def _failure(self, refused: CallRefused) -> CoSimulationError:
        s = self.scenario
        slave = self.slaves.get(refused.instance)
        if slave is not None and refused.status != 2:  # after a discard the instance goes on
            slave.state = "fatal" if refused.status == 4 else "error"  # a status outside the set: an error
        own = [m for inst, status, m in self.messages
               if inst == refused.instance and status in ("discard", "error", "fatal")]
        where = "" if refused.point is None else f" in the step from t = {s.time(refused.point):g} s"
        unknown = "" if 0 <= refused.status < len(STATUS) else " (not an FMI status)"
        message = (f"{refused.instance}: {refused.function}{where} returned {status_name(refused.status)}{unknown}"
                   + (f": {own[-1]}" if own else " (the FMU logged no message)"))
        result = self.result
        if result is None:
            result = Result(s, (), (), np.zeros(0), np.zeros((0, 0)), messages=self.messages,
                            algorithm=self.algorithm)
        result.error = message
        return CoSimulationError(message, result)


def run_scenario(scenario: Scenario, algorithm: str | None = None, initial_exchange: bool | None = None,
                 log: LogSink | None = print_log, progress: Callable[[float], None] | None = None,
                 kernel: bool | None = None, pool: "InstancePool | None" = None) -> Result:
    """Run a scenario (from `load_scenario`) and return what it recorded.

    `algorithm` and `initial_exchange` override the scenario's. FMU messages go to `log`
    (default: stderr, `[instance] status: message`; None keeps them only in
    `Result.messages`). `progress(fraction)` is called about a hundred times. `kernel`, `pool`: as Master's.
    Raises CoSimulationError, carrying the rows recorded so far, when an FMU fails;
    the FMUs are freed and their folders removed in every case.
    """
    with Master(scenario, algorithm, initial_exchange, log, progress, kernel, pool) as master:
        return master.run()
