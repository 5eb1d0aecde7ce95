"""The paper's transition signal (eq. 3): its names and its rule, in one place.

A CPG FMU's reversibility r_X (an Integer parameter; X a group: i, j, flexor, extensor)
changes during a run through two inputs, a Boolean s_X and an Integer dr_X: the
reversibility in force is r_X + s_X * dr_X (`in_force`; the C FMUs' is `cpg_model_in_force`
in fmu_src/_shared/cpg_model.h, tests/native/test_transition_rule.py holds the two equal),
which the FMU's output r_X_eff shows. A scenario's schedule may ask for a reversibility,
`r_X = target`: `signal` is the s_X, dr_X that put it in force, `check_in_force` refuses a
dr_X that never is. The co-simulation layer calls these on its instances and variables
(`cosim.system`; the attributes used are the Protocols below) without knowing the CPG.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import replace
from typing import Any, Protocol


class _Variable(Protocol):
    name: str
    path: str  #: instance.variable
    type: str  #: FMI type: Integer, Boolean, ...
    causality: str


class _Instance(Protocol):
    name: str
    variables: dict[str, Any]  #: name -> _Variable

    def start_value(self, variable: Any) -> Any: ...


def in_force(r: int, s: bool | int, dr: int) -> int:
    """The reversibility in force (eq. 3): r + s * dr, `s` true (1) or false (0)."""
    return r + s * dr


def signal_names(group: str) -> tuple[str, str]:
    """(s_X, dr_X): the names of the inputs that change reversibility r_X of `group` X."""
    return f"s_{group}", f"dr_{group}"


def effective_group(name: str) -> str | None:
    """X when `name` is r_X_eff, the output showing the reversibility in force; else None."""
    return name[2:-4] or None if name.startswith("r_") and name.endswith("_eff") else None


def signal_inputs(instance: _Instance, variable: _Variable) -> tuple[Any, Any] | None:
    """(s_X, dr_X) when `variable` is a reversibility parameter r_X that the instance's FMU
    changes by the transition signal, a Boolean input s_X and an Integer input dr_X; else None."""
    if variable.causality != "parameter" or variable.type != "Integer" or not variable.name.startswith("r_"):
        return None
    s_name, dr_name = signal_names(variable.name.removeprefix("r_"))
    s, dr = instance.variables.get(s_name), instance.variables.get(dr_name)
    if s is None or dr is None or (s.causality, s.type, dr.causality, dr.type) != ("input", "Boolean", "input",
                                                                                   "Integer"):
        return None
    return s, dr


def signal(instance: _Instance, variable: _Variable, target: int) -> tuple[tuple[Any, Any], ...]:
    """The transition signal that puts reversibility `target` of r_X `variable` in force:
    s_X = true, dr_X = target - the start value of r_X."""
    s, dr = signal_inputs(instance, variable)
    start = instance.start_value(variable)
    if start is None:
        raise ValueError(f"{variable.path} = {target!r}: {variable.path} has no start value to change from; give "
                         f"it one in [instances.{instance.name}.parameters]")
    return (s, True), (dr, target - start)


def requested(instance: _Instance, variable: _Variable, value: Any, where: str, coerce) -> \
        tuple[int, tuple[tuple[Any, Any], ...]] | None:
    """For a schedule entry `where` setting `variable` to `value`: None unless `variable` is a
    reversibility r_X with its signal; else (the target, the signal's (input, value) pairs),
    each value made the variable's type by `coerce(variable, value, where)`. ValueError for a
    target below 1."""
    if signal_inputs(instance, variable) is None:
        return None
    target = coerce(variable, value, where)
    if target < 1:
        raise ValueError(f"{where} = {value!r}: a reversibility in force must be at least 1")
    return target, tuple((s, coerce(s, x, where)) for s, x in signal(instance, variable, target))


def with_targets(scenario):
    """The scenario (`cosim.system.Scenario`) with the signal of each reversibility its schedule
    asks for worked out again from the instances' start values (after a sweep changed them)."""
    schedule = []
    for change in scenario.schedule:
        values = dict(change.values)
        for variable, target in change.targets:
            values.update(signal(scenario.instances[variable.instance], variable, target))
        schedule.append(replace(change, values=tuple(values.items())))
    return replace(scenario, schedule=tuple(schedule))


def check_in_force(changes, instances: dict[str, _Instance], connected: dict[str, str],
                   seen: dict[tuple[int, str], str]) -> None:
    """Refuse a scheduled dr_X != 0 that is never in force: its s_X is false from the change
    until dr_X changes again (or the run ends), so r_X + s_X * dr_X never uses it. `changes`
    are the schedule's (`cosim.system.Change`, in time order), `connected` the inputs a
    connection drives, `seen` the entry setting each (point, input)."""
    for instance in instances.values():
        for r in instance.variables.values():
            pair = signal_inputs(instance, r)
            if pair is None or pair[0].path in connected:
                continue
            s, dr = pair
            s_changes = [(c.point, x) for c in changes for v, x in c.values if v == s]
            dr_changes = [(c, x) for c in changes for v, x in c.values if v == dr]
            s_points = [p for p, _ in s_changes]
            trues = list(itertools.accumulate((bool(x) for _, x in s_changes), initial=0))  # true s_X so far
            for k, (change, value) in enumerate(dr_changes):
                following = dr_changes[k + 1][0] if k + 1 < len(dr_changes) else None
                end = math.inf if following is None else following.point
                held = bisect.bisect_right(s_points, change.point)  # the s_X changes at or before the change
                s_in_force = s_changes[held - 1][1] if held else instance.start_value(s)
                if value == 0 or s_in_force or trues[bisect.bisect_left(s_points, end)] > trues[held]:
                    continue  # (the last: an s_X = true after the change, before dr_X changes again)
                until = "the end of the run" if following is None else f"t = {following.time!r} s"
                raise ValueError(f"{seen[change.point, dr.path]} = {value!r}: never in force: {s.path} is false from "
                                 f"t = {change.time!r} s to {until} (in force: {r.name} + {s.name} * {dr.name}, "
                                 f"eq. 3); set {s.path} = true too, or ask for the reversibility: "
                                 f"{r.path} = {in_force(instance.start_value(r), True, value)}")
