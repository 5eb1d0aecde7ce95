"""The stepping kernel: the master's loop over communication steps in C, for native FMUs.

With native FMUs one communication step costs a few microseconds of the FMUs' own work,
and the Python loop around them (one ctypes call per doStep and batched get and set, the
input comparison, the record copy) costs more than that. The kernel (`kernel.c`) runs a
stretch of steps -- from one schedule change, progress point or interrupt check to the
next -- in one ctypes call: it calls the binaries' own fmi2DoStep/fmi3DoStep and batched
get and set functions through their addresses, on the plan's own value stores, gather
buffers and record rows (`plan.Plan`), in the order of the coupling's phases. The Python
master keeps everything else (loading, the plan, the schedule, the records' columns), so a
run gives the same bits either way.

`kernel.c` is compiled on first use with the system C compiler (as the native FMUs are)
into `kernel/` of the user's private cache (`paths.private_cache`: never a folder another
user could write, since what is there is loaded as code), under the hash of its source and
flags; without a compiler, or where the cache cannot be written, the master keeps its
Python loop. A cache folder or kernel file another user could have written is refused
(`paths.NotPrivate`, one line). Python FMUs always run in the Python loop (an FMU's Python
code must not run inside a C loop that Ctrl-C cannot reach).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..core.files import temporary_beside
from ..paths import check_private, private_cache
from .interrupts import Deferred
from .loop import CallRefused
from .plan import Gather, Plan, Slave
from .recorder import Result

SOURCE = Path(__file__).with_name("kernel.c")
FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off")
#: Most FMI 3 Booleans one batched call of the kernel moves (kernel.c's MAX_BOOLS).
MAX_BOOLS = 256
OP_SET, OP_STEP, OP_GET = 0, 1, 2
KIND_REAL, KIND_INT, KIND_BOOL = 0, 1, 2
#: Wall-clock seconds after which one kernel call returns (at a step's end), so that a noted Ctrl-C
#: or SIGTERM stops a run of heavy steps within about that long.
MAX_CALL_SECONDS = 0.25


class Op(ctypes.Structure):
    _fields_ = [("op", ctypes.c_int), ("fmi3", ctypes.c_int), ("kind", ctypes.c_int), ("has_last", ctypes.c_int),
                ("fn", ctypes.c_void_p), ("instance", ctypes.c_void_p), ("vr", ctypes.c_void_p),
                ("n", ctypes.c_size_t), ("buffer", ctypes.c_void_p), ("gather", ctypes.c_void_p),
                ("store", ctypes.c_void_p), ("last", ctypes.c_void_p)]


class Record(ctypes.Structure):
    _fields_ = [("store", ctypes.c_void_p), ("kind", ctypes.c_int), ("n", ctypes.c_size_t),
                ("slots", ctypes.c_void_p), ("columns", ctypes.c_void_p), ("rows", ctypes.c_void_p),
                ("width", ctypes.c_size_t)]


class CPlan(ctypes.Structure):
    """kernel.c's plan: the operations of a step, the records, and the stretch of steps to run."""

    _fields_ = [("ops", ctypes.POINTER(Op)), ("n_ops", ctypes.c_int), ("records", ctypes.POINTER(Record)),
                ("n_records", ctypes.c_int), ("start", ctypes.c_double), ("h", ctypes.c_double),
                ("every", ctypes.c_longlong), ("n0", ctypes.c_longlong), ("n1", ctypes.c_longlong),
                ("skip_sets", ctypes.c_int), ("rows", ctypes.c_longlong), ("at", ctypes.c_longlong),
                ("failed", ctypes.c_int), ("max_seconds", ctypes.c_double), ("reached", ctypes.c_longlong)]


@lru_cache(maxsize=None)
def library():
    """The compiled kernel's obb_steps (compiled now if needed), or None without a C compiler
    or when the compiler fails; looked for once per process. NotPrivate for a cache another user
    could write."""
    source = SOURCE.read_bytes()
    digest = hashlib.sha256(source + repr(FLAGS).encode()).hexdigest()[:16]
    path = private_cache("kernel") / f"obbcpg_kernel-{digest}.so"
    if not os.path.lexists(path) and not _compile(path):
        return None
    check_private(path, folder=False)
    steps = ctypes.CDLL(str(path)).obb_steps
    steps.argtypes = (ctypes.POINTER(CPlan),)
    steps.restype = ctypes.c_int
    return steps


def _compile(path: Path) -> bool:
    """Compile kernel.c into `path` (written whole or not at all: a concurrent compile of the same
    source gives the same file); False without a compiler, when it fails or `path` cannot be written."""
    from ..fmi.native.build import compiler  # only to compile: loading an existing kernel needs none of it

    cc = compiler()
    if cc is None:
        return False
    try:
        with temporary_beside(path) as tmp:
            if subprocess.run([cc, *FLAGS, str(SOURCE), "-o", str(tmp)], capture_output=True).returncode:
                raise _NotCompiled
    except (OSError, _NotCompiled):  # temporary_beside's FileError is an OSError
        return False
    return True


class _NotCompiled(Exception):
    """The compiler refused kernel.c (its temporary output is removed)."""


def _address(x) -> int:
    return ctypes.cast(x, ctypes.c_void_p).value or 0


class Stepper:
    """The kernel's plan of one Master run: the operations of a step and the record rows; the
    same interface as `loop.PythonLoop`.

    The operations point at the plan's own buffers and value-reference arrays (`plan.Plan`),
    the records at `result.values`, which the kernel fills row by row."""

    def __init__(self, steps_fn, plan: Plan, result: Result, start: float, h: float, every: int,
                 interrupts: Deferred | None = None):
        self.fn = steps_fn
        self.interrupts = interrupts if interrupts is not None else Deferred()
        self.plan, self.result = plan, result
        self.keep: list = []  # every buffer the plan points at, alive as long as the plan
        self.names: list[tuple[str, str]] = []  # (instance, FMI function) per operation
        ops = []
        for phase in plan.phases:
            for put in phase.sets:
                ops.append(self._values(OP_SET, put.fn, put.args, put.buffer, put.gather))
                self.names.append((put.instance, put.fn.__name__))
            for slave in phase.slaves:
                fmi3 = slave.adapter.PREFIX == "fmi3"
                ops.append(Op(op=OP_STEP, fmi3=int(fmi3), fn=_address(slave.adapter.raw(slave.step_name)),
                              instance=slave.component))
                self.names.append((slave.name, slave.step_name))
                for get in slave.gets:
                    ops.append(self._values(OP_GET, get.fn, get.args, get.args[3], None))
                    self.names.append((get.instance, get.fn.__name__))
        self.ops = (Op * max(1, len(ops)))(*ops)
        values = result.values
        if not (values.flags.c_contiguous and values.dtype == np.float64):
            raise ValueError("the result's rows must be one C-contiguous array of doubles")
        self.keep.append(values)
        recs = []
        for recorded in plan.recorded:
            store = recorded.store
            slots = np.ascontiguousarray(recorded.slots, dtype=np.intp)
            cols = np.ascontiguousarray(recorded.columns, dtype=np.intp)
            self.keep += [slots, cols]
            recs.append(Record(store=store.ctypes.data, kind=KIND_REAL if store.dtype == np.float64 else KIND_INT,
                               n=len(slots), slots=slots.ctypes.data, columns=cols.ctypes.data,
                               rows=values.ctypes.data, width=values.shape[1]))
        self.records = (Record * max(1, len(recs)))(*recs)
        self.c_plan = CPlan(ops=self.ops, n_ops=len(ops), records=self.records, n_records=len(recs), start=start,
                            h=h, every=every, max_seconds=MAX_CALL_SECONDS)
        self.ref = ctypes.byref(self.c_plan)

    def _values(self, op: int, fn, args, buffer, gather: Gather | None) -> Op:
        """The operation of a batched get or set (fn, args: the plan's call, see adapter.value_call)."""
        name = fn.__name__
        fmi3 = name.startswith("fmi3")
        kind = KIND_REAL if ctypes.sizeof(buffer) // len(buffer) == 8 else KIND_INT
        if fmi3 and name.endswith("Boolean"):
            kind = KIND_BOOL
        count = len(buffer)
        last = (ctypes.c_char * ctypes.sizeof(buffer))()  # the values last set, byte for byte
        self.keep += [buffer, last, args, gather]
        out = Op(op=op, fmi3=int(fmi3), kind=kind, fn=_address(fn if isinstance(fn, ctypes._CFuncPtr) else fn.raw),
                 instance=args[0].value if isinstance(args[0], ctypes.c_void_p) else args[0],
                 vr=_address(args[1]), n=count, buffer=ctypes.addressof(buffer), last=ctypes.addressof(last))
        if gather is not None:
            out.gather, out.store = gather.index.ctypes.data, gather.store.ctypes.data
        return out

    def record(self, row: int) -> None:
        """Record the stores as row `row`, as the kernel records: into the result's columns."""
        values = self.result.values[row]
        for recorded in self.plan.recorded:
            values[recorded.columns] = recorded.store[recorded.slots]
        self.result.rows = row + 1

    def fill(self) -> None:
        """Nothing: the kernel's records are in the result's columns already."""

    def steps(self, n0: int, n1: int, skip_sets: bool) -> None:
        """Steps n0 .. n1-1 (no sets if `skip_sets`), recording into the result, in calls of at most
        about MAX_CALL_SECONDS; CallRefused for a refused call, KeyboardInterrupt for a Ctrl-C or
        SIGTERM noted by `interrupts` between two calls."""
        plan = self.c_plan
        plan.skip_sets = int(skip_sets)
        while n0 < n1:
            plan.n0, plan.n1, plan.rows = n0, n1, self.result.rows
            status = self.fn(self.ref)
            self.result.rows = plan.rows
            if status:
                instance, function = self.names[plan.failed]
                raise CallRefused(instance, function, status, plan.at)
            n0 = plan.reached
            if n0 < n1 and self.interrupts.noted:
                raise KeyboardInterrupt


def eligible(slaves: list[Slave]) -> bool:
    """Whether the kernel can step these instances: all native (no PythonFMU), every FMI 3
    Boolean call within MAX_BOOLS values."""
    for slave in slaves:
        if not slave.adapter.native:
            return False
        for call in slave.gets + slave.sets:
            if call.fn.__name__ in ("fmi3GetBoolean", "fmi3SetBoolean") and len(call.args[3]) > MAX_BOOLS:
                return False
    return True
