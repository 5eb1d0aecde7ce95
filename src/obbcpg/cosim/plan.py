"""The plan of a run: value stores, value-reference arrays, buffers and the batched FMI calls of
one communication step, made once before the first step and shared by the Python loop
(`loop`) and the C kernel (`kernel`).

Outputs are read into a shared store per value type (one fixed slot per variable, each
instance's outputs contiguous); an instance's connected inputs are gathered from it into a
buffer of their own, or read in place when they sit there in order. Scheduled inputs have
slots after the outputs, so a record shows the values in force.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .adapter import C_TYPES, Fmi2Adapter, Fmi3Adapter
from .coupling import Coupling
from .system import Scenario, Variable


class Store:
    """One shared value buffer per FMI type; a variable has a fixed slot in its type's store."""

    def __init__(self, slots: dict[str, list[str]]):
        self.index = {t: {path: i for i, path in enumerate(paths)} for t, paths in slots.items()}
        self.c = {t: (C_TYPES[t] * max(1, len(paths)))() for t, paths in slots.items()}
        self.np = {t: np.ctypeslib.as_array(self.c[t]) for t in slots}

    def view(self, kind: str, first: int, count: int):
        """A ctypes array aliasing `count` slots of the store from `first` (no copy)."""
        c_type = C_TYPES[kind]
        return (c_type * count).from_buffer(self.c[kind], first * ctypes.sizeof(c_type))


@dataclass(slots=True)
class Gather:
    """Connected inputs not in order in the store: out[:] = store[index] before their set."""

    store: np.ndarray
    index: np.ndarray
    out: np.ndarray  #: aliases the set's buffer


@dataclass(slots=True)
class ValueGet:
    """One batched get of an instance's outputs of one type, into the store."""

    fn: Callable[..., int]  #: called as fn(*args) -> status (adapter.value_call)
    args: tuple
    instance: str


@dataclass(slots=True)
class ValueSet:
    """One batched set of an instance's connected inputs of one type, made only when the values
    in `buffer` changed (byte for byte) since the last set."""

    fn: Callable[..., int]  #: called as fn(*args) -> status (adapter.value_call)
    args: tuple
    buffer: Any  #: the ctypes array set
    gather: Gather | None  #: how `buffer` is filled, or None when it is a view of the store
    instance: str
    last: bytes | None = None  #: the values last set


@dataclass(slots=True)
class ScheduledSet:
    """The scheduled inputs of one instance and type at one change: a batched set of the values,
    and the store slots that show them."""

    fn: Callable[..., int]
    args: tuple
    instance: str
    slots: list[tuple[str, int, object]]  #: (type, slot, value) of each input


@dataclass(slots=True)
class Slave:
    """One running FMU instance and its planned calls."""

    name: str
    adapter: Fmi2Adapter | Fmi3Adapter
    state: str = "instantiated"  #: instantiated, initialising, running, error, fatal or freed
    component: Any = None  #: the fmi2Component / fmi3Instance, once instantiated
    do_step: Callable[[float, float], int] | None = None  #: do_step(t, h) -> status, once instantiated
    sets: list[ValueSet] = field(default_factory=list)
    gets: list[ValueGet] = field(default_factory=list)

    @property
    def step_name(self) -> str:
        """The FMI function of a step, fmi2DoStep or fmi3DoStep."""
        return f"{self.adapter.PREFIX}DoStep"


@dataclass(slots=True)
class Phase:
    """Part of a communication step (coupling.Coupling.phases): the sets of these instances'
    inputs, then each instance's step and gets."""

    sets: list[ValueSet]
    slaves: list[Slave]


@dataclass(slots=True)
class Recorded:
    """The recorded columns of one store: result.values[row, columns] = store[slots]."""

    store: np.ndarray
    slots: np.ndarray
    columns: np.ndarray


@dataclass
class Plan:
    """The plan of one run (`make_plan`)."""

    store: Store
    phases: list[Phase]  #: the phases of one communication step
    changes: dict[int, list[ScheduledSet]]  #: communication point -> the schedule's sets there
    recorded: list[Recorded]  #: per store type with a recorded variable


def make_plan(scenario: Scenario, slaves: dict[str, Slave], coupling: Coupling) -> Plan:
    """The plan of `scenario` on its instantiated `slaves` (their gets and sets are filled in)."""
    s = scenario
    connected = {c.target.path: c.source for c in s.connections}
    scheduled = {v.path: v for change in s.schedule for v, _ in change.values}
    # Slots: every instance's needed outputs, contiguous per instance and type, then scheduled inputs.
    needed = {c.source.path for c in s.connections} | {v.path for v in s.record}
    slots: dict[str, list[str]] = {t: [] for t in C_TYPES}
    outputs: dict[str, dict[str, list[Variable]]] = {}
    for name in s.order:
        per_type = outputs.setdefault(name, {t: [] for t in C_TYPES})
        for v in s.instances[name].outputs():
            if v.path in needed:
                per_type[v.type].append(v)
                slots[v.type].append(v.path)
    for path, v in scheduled.items():
        slots[v.type].append(path)
    store = Store(slots)
    for path, v in scheduled.items():
        store.np[v.type][store.index[v.type][path]] = s.instances[v.instance].start_value(v)
    for name in s.order:
        slave = slaves[name]
        for kind, variables in outputs[name].items():
            if variables:
                first = store.index[kind][variables[0].path]
                fn, args = slave.adapter.value_call("get", kind, _vrs(variables), len(variables),
                                                    store.view(kind, first, len(variables)))
                slave.gets.append(ValueGet(fn, args, name))
        inputs: dict[str, list[Variable]] = {t: [] for t in C_TYPES}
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
                buffer = (C_TYPES[kind] * len(index))()
                gather = Gather(store.np[kind], index, np.ctypeslib.as_array(buffer))
            fn, args = slave.adapter.value_call("set", kind, _vrs(variables), len(variables), buffer)
            slave.sets.append(ValueSet(fn, args, buffer, gather, name))
    # Scheduled inputs: one batched set per instance and type at each change.
    changes = {}
    for change in s.schedule:
        calls = []
        by_key: dict[tuple[str, str], list[tuple[Variable, object]]] = {}
        for v, value in change.values:
            by_key.setdefault((v.instance, v.type), []).append((v, value))
        for (name, kind), items in by_key.items():
            values = (C_TYPES[kind] * len(items))(*[int(x) if kind != "Real" else x for _, x in items])
            fn, args = slaves[name].adapter.value_call("set", kind, _vrs([v for v, _ in items]), len(items), values)
            calls.append(ScheduledSet(fn, args, name, [(kind, store.index[kind][v.path], value) for v, value in items]))
        changes[change.point] = calls
    # Recorded columns: (store, its slots, the result columns they go to), per type.
    recorded = []
    for kind in C_TYPES:
        columns = [c for c, v in enumerate(s.record) if v.type == kind]
        if columns:
            slots_ = np.array([store.index[kind][s.record[c].path] for c in columns], dtype=np.intp)
            recorded.append(Recorded(store.np[kind], slots_, np.array(columns, dtype=np.intp)))
    phases = [Phase([x for n in group for x in slaves[n].sets], [slaves[n] for n in group])
              for group in coupling.phases(list(s.order))]
    return Plan(store, phases, changes, recorded)


def _vrs(variables: list[Variable]):
    return (ctypes.c_uint * len(variables))(*[v.value_reference for v in variables])
