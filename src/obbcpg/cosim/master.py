"""The co-simulation master: runs a `Scenario` through FMI 2.0 or FMI 3.0 (the FMUs reached
through `adapter.Fmi2Adapter` or `adapter.Fmi3Adapter`, as each instance's FMU declares).

Fixed communication step h; communication point n is at t_n = start + n * h.
- Gauss-Seidel: instances step one after the other in connection-graph order; each
  gets, before its step from t_n, the outputs its sources have just produced at t_n+1.
- Jacobi: every instance gets the outputs of communication point t_n, then all step.
  The coupled signals arrive one communication step later than with Gauss-Seidel.
  At t_0 the inputs get the outputs of initialisation (`initial_exchange`), or keep
  their start values (initial_exchange = false: what fmpy's SSP master does).
Scheduled inputs are set at their communication point, before the step that starts there.

One batched get per instance per value type per step, and one batched set when those
inputs' values changed (bit for bit) since the last set, straight through the FMI
functions with value-reference arrays and buffers made once: outputs are read into a
shared store per type, and an instance's inputs are gathered from it (or read in place
when they sit there in order). With native FMUs the steps between two schedule changes,
progress points or interrupt checks run in C (`kernel`), on the same buffers and in the
same order. FMU log messages are forwarded with
the instance name. Every path out -- success, FMU error, Python error, Ctrl-C --
terminates and frees every instance and removes the extracted FMUs.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import signal
import threading
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from . import kernel as _kernel
from .adapter import C_TYPES as _C_TYPES, Fmi2Adapter, Fmi3Adapter, adapter_for, extract_instance
from .recorder import Result
from .system import Scenario, Variable

if TYPE_CHECKING:
    from .pool import InstancePool

#: FMI 2.0 (and 3.0, which has no pending) status codes, by value.
STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")

#: Communication steps between two looks at a pending Ctrl-C: Python loop, C kernel.
INTERRUPT_CHECK_STEPS = 50
KERNEL_CHECK_STEPS = 500

#: Characters a file URI carries as they are. pythonfmu 0.7.0 decodes only %20 of the
#: resource URI, so an FMU extracted under any other character cannot find its script
#: (a host crash); the master extracts only into folders named with these.
URI_SAFE = re.compile(r"[A-Za-z0-9/._~-]*")

#: Signals the master treats as Ctrl-C: noted during FMI calls, raised between them.
INTERRUPTS = (signal.SIGINT, signal.SIGTERM)

#: A log sink: (instance, status name, category, message).
LogSink = Callable[[str, str, str, str], None]


def print_log(instance: str, status: str, category: str, message: str) -> None:
    """The default log sink: one line on stderr, `[instance] status: message`."""
    print(f"[{instance}] {status}: {message}", file=sys.stderr)


class CoSimulationError(RuntimeError):
    """An FMU refused a call mid-run. `result` holds the rows recorded before it."""

    def __init__(self, message: str, result: Result):
        super().__init__(message)
        self.result = result


class _Stepped(Exception):
    """An FMI call returned discard, error or fatal (internal: turned into CoSimulationError)."""

    def __init__(self, instance: str, function: str, status: int):
        self.instance, self.function, self.status = instance, function, status


def _callbacks(sink: Callable[[str, int, str, str], None]):
    """fmi2CallbackFunctions whose logger calls sink(instance, status, category, message)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    def logger(env, instance, status, category, message):
        sink(_text(instance), status, _text(category), _text(message))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(callbacks))  # formats the variadic message in C
    return callbacks


def _text(raw) -> str:
    return raw.decode("utf-8", "replace") if raw else ""


class _Store:
    """One shared value buffer per FMI type; a variable has a fixed slot in its type's store."""

    def __init__(self, slots: dict[str, list[str]]):
        self.index = {t: {path: i for i, path in enumerate(paths)} for t, paths in slots.items()}
        self.c = {t: (_C_TYPES[t] * max(1, len(paths)))() for t, paths in slots.items()}
        self.np = {t: np.ctypeslib.as_array(self.c[t]) for t in slots}

    def view(self, kind: str, first: int, count: int):
        """A ctypes array aliasing `count` slots of the store from `first` (no copy)."""
        c_type = _C_TYPES[kind]
        return (c_type * count).from_buffer(self.c[kind], first * ctypes.sizeof(c_type))


class _Slave:
    """One running FMU instance and its precomputed calls."""

    def __init__(self, name: str, fmu: Fmi2Adapter | Fmi3Adapter):
        self.name = name
        self.fmu = fmu
        self.component = None  #: the fmi2Component / fmi3Instance, once instantiated
        self.do_step = None  #: do_step(t, h) -> status, once instantiated
        self.step_name = f"{fmu.PREFIX}DoStep"
        #: (set function, its arguments, buffer, gather indices or None, name, [bytes last set or None])
        self.sets: list[tuple] = []
        self.gets: list[tuple] = []  #: (get function, its arguments (into a store view), name)
        self.state = "instantiated"
        self.native = True  #: no PythonFMU (the C kernel may step it)


class Master:
    """Loads the FMUs of a scenario into a temporary folder, runs it, always cleans up.

    Use as a context manager; `run()` returns the Result (or raises CoSimulationError).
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
        if self.algorithm not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"algorithm = {self.algorithm!r}: must be gauss-seidel or jacobi")
        self.initial_exchange = scenario.initial_exchange if initial_exchange is None else initial_exchange
        self.log = log
        self.progress = progress
        self.kernel = kernel
        self.done = False  #: the run ended well (its instances may go back to a pool)
        self.stepper: _kernel.Stepper | None = None  #: the C kernel's plan, when it steps this run
        self.messages: list[tuple[str, str, str]] = []
        self.tmp: Path | None = None
        self.slaves: dict[str, _Slave] = {}

    # -- set-up and clean-up -----------------------------------------------------------
    def __enter__(self) -> "Master":
        # While the FMUs are loaded SIGTERM is Ctrl-C: noted during FMI calls, else raised as
        # KeyboardInterrupt, so the instances are freed, their folder removed, rows kept.
        self._sigterm = None
        if threading.current_thread() is threading.main_thread():
            self._sigterm = signal.signal(signal.SIGTERM, _raise_interrupt)
        previous = self._defer_interrupts()
        try:
            self._load()
        except _Stepped as failure:
            error = self._failure(failure)
            self.close()
            raise error from None
        except BaseException:
            self.close()
            raise
        finally:
            self._restore_interrupts(previous)
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _sink(self, instance: str, status: int, category: str, message: str) -> None:
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        self.messages.append((instance, label, message))
        if self.log is not None:
            try:
                self.log(instance, label, category, message)
            except Exception:  # a failing sink must not break the FMU call that logs
                pass

    def _load(self) -> None:
        s = self.scenario
        if self.pool is None:
            self.tmp = Path(tempfile.mkdtemp(prefix=f"obbcpg-{re.sub(r'[^A-Za-z0-9_.-]', '_', s.name)}-",
                                             dir=extraction_base()))
            self.callbacks = _callbacks(self._sink)
        for name in s.order:
            inst = s.instances[name]
            if self.pool is None:
                extract_instance(s, name, self.tmp / name)
                fmu = adapter_for(inst, self.tmp / name, name, self._sink)
                kept, callbacks = False, self.callbacks
            else:
                fmu, kept = self.pool.take(s, name, self._sink, extraction_base())
                callbacks = self.pool.callbacks()
            slave = _Slave(name, fmu)
            slave.native = fmu.native
            self.slaves[name] = slave
            if not kept:
                self._call(slave, "instantiate", lambda: fmu.instantiate(callbacks))
            slave.component, slave.state = fmu.component, "instantiated"
            slave.do_step = fmu.step_call()
            self._call(slave, "setupExperiment", lambda: fmu.setup_experiment(s.start, s.stop))
            for variable, value in inst.parameters:
                self._call(slave, f"set {variable.name}",
                           lambda v=variable, x=value: fmu.set_start(v.type, v.value_reference, x))
            self._call(slave, "enterInitializationMode", fmu.enter_initialization)
            slave.state = "initialising"
            self._call(slave, "exitInitializationMode", fmu.exit_initialization)
            slave.state = "running"
            if self.interrupted:
                raise KeyboardInterrupt

    def _call(self, slave: _Slave, what: str, call) -> None:
        """A set-up call; an fmpy failure becomes a CoSimulationError-ready _Stepped."""
        from fmpy.fmi1 import FMICallException

        try:
            call()
        except FMICallException as error:
            raise _Stepped(slave.name, what, error.status) from None
        except Exception as error:  # fmpy raises bare Exception when instantiate returns NULL
            raise _Stepped(slave.name, f"{what} ({error})", 3) from None

    def close(self) -> None:
        """Terminate and free every instance (or give them back to the pool after a run that
        ended well), then remove the extracted FMUs. Never raises."""
        slaves = list(self.slaves.values())
        if self.pool is not None and self.done and all(x.state == "running" for x in slaves):
            for slave in slaves:
                self.pool.give(self.scenario.instances[slave.name], slave.name, slave.fmu)
            slaves = []
        for slave in reversed(slaves):
            if slave.state in ("running", "initialising"):
                try:
                    slave.fmu.terminate()
                except Exception:  # noqa: BLE001 -- tear-down goes on
                    pass
            slave.fmu.free()
            slave.state = "freed"
        self.slaves = {}
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None
        if getattr(self, "_sigterm", None) is not None:
            signal.signal(signal.SIGTERM, self._sigterm)
            self._sigterm = None

    # -- the plan: buffers, value references and the calls of one step ------------------
    def _plan(self) -> None:
        s = self.scenario
        connected = {c.target.path: c.source for c in s.connections}
        scheduled = {v.path: v for change in s.schedule for v, _ in change.values}
        # Slots: every instance's needed outputs, contiguous per instance and type, then scheduled inputs.
        needed = {c.source.path for c in s.connections} | {v.path for v in s.record}
        slots: dict[str, list[str]] = {t: [] for t in _C_TYPES}
        outputs: dict[str, dict[str, list[Variable]]] = {}
        for name in s.order:
            per_type = outputs.setdefault(name, {t: [] for t in _C_TYPES})
            for v in s.instances[name].outputs():
                if v.path in needed:
                    per_type[v.type].append(v)
                    slots[v.type].append(v.path)
        for path, v in scheduled.items():
            slots[v.type].append(path)
        self.store = store = _Store(slots)
        for path, v in scheduled.items():
            store.np[v.type][store.index[v.type][path]] = s.instances[v.instance].start_value(v)
        for name in s.order:
            slave = self.slaves[name]
            for kind, variables in outputs[name].items():
                if variables:
                    first = store.index[kind][variables[0].path]
                    slave.gets.append((*slave.fmu.value_call("get", kind, _vrs(variables), len(variables),
                                                             store.view(kind, first, len(variables))), name))
            inputs: dict[str, list[Variable]] = {t: [] for t in _C_TYPES}
            for v in s.instances[name].inputs():
                if v.path in connected:
                    inputs[v.type].append(v)
            for kind, variables in inputs.items():
                if not variables:
                    continue
                index = np.array([store.index[kind][connected[v.path].path] for v in variables], dtype=np.intp)
                if np.array_equal(index, np.arange(index[0], index[0] + len(index))):
                    buffer, gather = store.view(kind, int(index[0]), len(index)), None
                else:
                    buffer = (_C_TYPES[kind] * len(index))()
                    gather = (store.np[kind], index, np.ctypeslib.as_array(buffer))
                slave.sets.append((*slave.fmu.value_call("set", kind, _vrs(variables), len(variables), buffer),
                                   buffer, gather, name, [None]))
        # Scheduled inputs: one batched set per instance and type at each change.
        self.changes = []
        for change in s.schedule:
            calls = []
            by_key: dict[tuple[str, str], list[tuple[Variable, object]]] = {}
            for v, value in change.values:
                by_key.setdefault((v.instance, v.type), []).append((v, value))
            for (name, kind), items in by_key.items():
                values = (_C_TYPES[kind] * len(items))(*[int(x) if kind != "Real" else x for _, x in items])
                fn, args = self.slaves[name].fmu.value_call("set", kind, _vrs([v for v, _ in items]), len(items),
                                                            values)
                slots_ = [(kind, store.index[kind][v.path], value) for v, value in items]
                calls.append((fn, args, name, slots_))
            self.changes.append((change.point, calls))
        # Recorded columns: (store, its slots, the result columns they go to), per type.
        self.columns = []
        for kind in _C_TYPES:
            columns = [c for c, v in enumerate(s.record) if v.type == kind]
            if columns:
                slots = np.array([store.index[kind][s.record[c].path] for c in columns], dtype=np.intp)
                self.columns.append((store.np[kind], slots, np.array(columns, dtype=np.intp)))
        if self.algorithm == "gauss-seidel":
            self.phases = [(self.slaves[n].sets, [self.slaves[n]]) for n in s.order]
        else:
            self.phases = [([x for n in s.order for x in self.slaves[n].sets], [self.slaves[n] for n in s.order])]

    # -- running -------------------------------------------------------------------------
    def run(self) -> Result:
        """Run from start to stop. Raises CoSimulationError (with the partial Result) when an FMU fails."""
        s = self.scenario
        self._plan()
        names = tuple(v.path for v in s.record)
        # s.time(r * record_every) for every row: start + point * step, the same two roundings
        times = s.start + (np.arange(s.rows, dtype=np.int64) * s.record_every).astype(np.float64) * s.step
        self.result = Result(s, names, tuple(v.type for v in s.record), times, np.zeros((s.rows, len(names))),
                             messages=self.messages, algorithm=self.algorithm)
        self.stepper = self._stepper()
        # The Python loop's records copy the stores whole (one copy per type), the columns picked out
        # at the end; the kernel's go straight into the result's columns.
        self._raw = [] if self.stepper is not None else \
            [(store, np.zeros((s.rows, len(store))), slots, columns) for store, slots, columns in self.columns]
        every = s.record_every
        changes = dict(self.changes)
        check = INTERRUPT_CHECK_STEPS if self.stepper is None else KERNEL_CHECK_STEPS
        checks = range(check, s.steps, check)
        boundaries = sorted(set(changes) | set(self._progress_points()) | set(checks) | {s.steps})
        n = 0
        previous = self._defer_interrupts()
        try:
            for slave in self.slaves.values():
                for fn, args, name in slave.gets:
                    _check(fn(*args), name, fn)
            self._record(0)
            if self.algorithm == "jacobi" and not self.initial_exchange:
                # No exchange at the start: the first step runs on the inputs' start values.
                self._stretch(0, 1, True)
                n = 1
            for end in boundaries:
                if self.interrupted:
                    raise KeyboardInterrupt
                if end > n:
                    self._stretch(n, end, False)
                    n = end
                if end in changes:
                    self._apply(changes[end])
                    if end % every == 0:
                        self._record(end // every)  # the row shows the scheduled inputs now in force
                if self.progress is not None:
                    self.progress(n / s.steps)
            if self.interrupted:
                raise KeyboardInterrupt
            self.done = True
        except _Stepped as failure:
            raise self._failure(failure) from None
        finally:
            self._fill()
            self._restore_interrupts(previous)
        return self.result

    # Ctrl-C must not raise inside an FMU's Python code (pythonfmu turns it into a fatal
    # error that corrupts the interpreter): while FMUs are loaded or stepped it is only
    # noted, and raised between FMI calls.
    # SIGTERM is treated the same way.
    def _defer_interrupts(self):
        self.interrupted = False
        if threading.current_thread() is threading.main_thread():
            return [(number, signal.signal(number, self._note_interrupt)) for number in INTERRUPTS]
        return None

    @staticmethod
    def _restore_interrupts(previous) -> None:
        for number, handler in previous or ():
            signal.signal(number, handler)

    def _note_interrupt(self, signum, frame) -> None:
        self.interrupted = True

    def _progress_points(self) -> list[int]:
        if self.progress is None:
            return []
        steps = self.scenario.steps
        return [steps * i // 100 for i in range(1, 100) if steps * i // 100 > 0]

    def _apply(self, calls) -> None:
        """Set the scheduled inputs of one change (one batched call per instance and type)."""
        store = self.store.np
        for fn, args, name, slots in calls:
            _check(fn(*args), name, fn)
            for kind, index, value in slots:
                store[kind][index] = value

    def _record(self, row: int) -> None:
        if self.stepper is not None:  # as the kernel records: into the result's columns
            values = self.result.values[row]
            for store, slots, columns in self.columns:
                values[columns] = store[slots]
        for store, raw, _, _ in self._raw:
            raw[row] = store
        self.result.rows = row + 1

    def _fill(self) -> None:
        """The recorded columns of the rows so far, from the copies of the stores."""
        rows = self.result.rows
        for _, raw, slots, columns in self._raw:
            self.result.values[:rows, columns] = raw[:rows][:, slots]

    def _stepper(self) -> "_kernel.Stepper | None":
        """The C kernel's plan for this run, or None for the Python loop (see `kernel` of Master)."""
        if self.kernel is False:
            return None
        slaves = list(self.slaves.values())
        steps = _kernel.library() if _kernel.eligible(slaves) else None
        if steps is None:
            if self.kernel:
                raise ValueError(f"{self.scenario.path}: the C kernel cannot step this run (it needs native FMUs "
                                 f"and a C compiler)")
            return None
        s = self.scenario
        return _kernel.Stepper(steps, self.phases, self.columns, self.result.values, s.start, s.step, s.record_every)

    def _stretch(self, n0: int, n1: int, no_exchange: bool) -> None:
        """Communication steps n0 .. n1-1 in the C kernel or the Python loop; `no_exchange`:
        no sets (the first step without an initial exchange)."""
        if self.stepper is None:
            self._steps(n0, n1, [([], phase[1]) for phase in self.phases] if no_exchange else self.phases)
            return
        self.result.rows, failure = self.stepper.steps(n0, n1, no_exchange, self.result.rows)
        if failure is not None:
            status, instance, function, point = failure
            refused = _Stepped(instance, function, status)
            refused.point = point
            raise refused

    def _steps(self, n0: int, n1: int, phases) -> None:
        """Communication steps n0 .. n1-1, recording after each step that ends on a recorded point."""
        s = self.scenario
        start, h, every = s.start, s.step, s.record_every
        take, record = np.take, self._record
        n = n0
        try:
            for n in range(n0, n1):
                t = start + n * h
                for sets, slaves in phases:
                    for fn, args, buffer, gather, name, last in sets:
                        if gather is not None:
                            take(gather[0], gather[1], out=gather[2])
                        values = bytes(buffer)
                        if values != last[0]:  # an input keeps its value until set: set only a change
                            status = fn(*args)
                            if status > 1:
                                raise _Stepped(name, fn.__name__, status)
                            last[0] = values
                    for slave in slaves:
                        status = slave.do_step(t, h)
                        if status > 1:
                            raise _Stepped(slave.name, slave.step_name, status)
                        for fn, args, name in slave.gets:
                            status = fn(*args)
                            if status > 1:
                                raise _Stepped(name, fn.__name__, status)
                if (n + 1) % every == 0:
                    record((n + 1) // every)
        except _Stepped as failure:
            failure.point = n
            raise

    def _failure(self, failure: _Stepped) -> CoSimulationError:
        s = self.scenario
        slave = self.slaves.get(failure.instance)
        if slave is not None and failure.status >= 3:
            slave.state = "error" if failure.status == 3 else "fatal"
        own = [m for inst, status, m in self.messages if inst == failure.instance and status in ("discard", "error", "fatal")]
        status = STATUS[failure.status] if 0 <= failure.status < len(STATUS) else str(failure.status)
        result = getattr(self, "result", None)
        point = getattr(failure, "point", None)
        where = "" if point is None else f" in the step from t = {s.time(point):g} s"
        message = (f"{failure.instance}: {failure.function}{where} returned {status}"
                   + (f": {own[-1]}" if own else " (the FMU logged no message)"))
        if result is None:
            result = Result(s, (), (), np.zeros(0), np.zeros((0, 0)), messages=self.messages,
                            algorithm=self.algorithm)
        result.error = message
        return CoSimulationError(message, result)


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def extraction_base() -> str:
    """The folder the master extracts FMUs under: the temporary folder (TMPDIR) when its
    path needs no percent-encoding in a file URI, else the first such of /tmp, /var/tmp.
    ValueError when there is none."""
    for folder in (tempfile.gettempdir(), "/tmp", "/var/tmp"):
        folder = os.path.realpath(folder)
        if URI_SAFE.fullmatch(folder) and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return folder
    raise ValueError(f"temporary folder {tempfile.gettempdir()!r}: FMUs cannot be extracted under a path with "
                     f"characters other than letters, digits and /._~-; set TMPDIR to such a folder")


def _vrs(variables: list[Variable]):
    return (ctypes.c_uint * len(variables))(*[v.value_reference for v in variables])


def _check(status: int, instance: str, fn) -> None:
    if status > 1:
        raise _Stepped(instance, getattr(fn, "__name__", "FMI call"), status)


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
