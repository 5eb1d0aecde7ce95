"""The system structure of a co-simulation: instances, variables, connections, schedule,
experiment. Plain data, made by `scenario.load_scenario` and read by every runner; and
`stepping_order`, the order of the connection graph."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Variable:
    """One FMU variable of one instance, as modelDescription.xml declares it."""

    instance: str
    name: str
    type: str  #: Real, Integer, Boolean, String or Enumeration
    causality: str  #: parameter, calculatedParameter, input, output, local, independent
    variability: str
    value_reference: int
    start: Any  #: typed start value, or None
    min: Any = None  #: Real or Integer: the least value the FMU accepts (its declared min), or None
    max: Any = None  #: ... the greatest (its declared max), or None
    choices: tuple[str, ...] | None = None  #: String: the values it accepts (fmi.declarations.CHOICES)

    @property
    def path(self) -> str:
        """`instance.variable`, the name used in scenario files and CSV headers."""
        return f"{self.instance}.{self.name}"


@dataclass(frozen=True)
class Instance:
    """One FMU instance: the file, what modelDescription.xml says, and the start values to set."""

    name: str
    fmu: Path
    guid: str
    model_identifier: str
    model_name: str
    variables: dict[str, Variable]
    parameters: tuple[tuple[Variable, Any], ...]  #: start values set before initialisation
    fmi_version: int = 2  #: 2 or 3 (the native flavour builds both)

    def outputs(self) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == "output"]

    def inputs(self) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == "input"]

    def start_value(self, variable: Variable) -> Any:
        """The value the variable starts with: the scenario's, else the FMU's own."""
        for v, value in self.parameters:
            if v is variable:
                return value
        return variable.start

    @property
    def update_period(self) -> float | None:
        """s between the discrete updates of an FMU updated on a clock of its own (a CPG,
        core.timing): the start value of its `update_period` parameter; None without one.
        The one place that parameter is looked up."""
        variable = self.variables.get("update_period")
        return None if variable is None or variable.causality != "parameter" else float(self.start_value(variable))


@dataclass(frozen=True)
class Connection:
    """An output of one instance driving an input of another."""

    source: Variable
    target: Variable
    entry: str  #: where it was written, e.g. "connections[2] 'cpg.flexor_* -> legs.flexor_*'"


@dataclass(frozen=True)
class Change:
    """A schedule entry: at communication point `point` (time `time`), set inputs to values."""

    time: float
    point: int
    values: tuple[tuple[Variable, Any], ...]
    label: str
    #: reversibilities asked for (r_X = target, as written); `values` holds the transition
    #: signal that puts each in force (s_X = true, dr_X = target - r_X; core.transition.signal)
    targets: tuple[tuple[Variable, int], ...] = ()


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; `load_scenario` makes one."""

    path: Path
    name: str
    description: str
    instances: dict[str, Instance]
    connections: tuple[Connection, ...]
    schedule: tuple[Change, ...]
    start: float  #: s
    stop: float  #: s
    step: float  #: s, communication step
    steps: int  #: communication steps from start to stop
    algorithm: str
    initial_exchange: bool  #: Jacobi only: pass the outputs of initialisation to the first step
    record: tuple[Variable, ...]
    record_every: int  #: record every this many communication steps
    order: tuple[str, ...]  #: instances in connection-graph order (Gauss-Seidel stepping order)
    flavour: str = "python"  #: which flavour of the FMUs it runs (scenario.FLAVOURS)

    def time(self, point: int) -> float:
        """Time (s) of communication point `point`: start + point * step."""
        return self.start + point * self.step

    @property
    def rows(self) -> int:
        """Recorded rows of a complete run, the start included."""
        return self.steps // self.record_every + 1

    def variable(self, path: str) -> Variable:
        """The variable named `instance.variable`; ValueError if there is none."""
        instance, _, name = path.partition(".")
        if instance not in self.instances or name not in self.instances[instance].variables:
            raise ValueError(f"{self.path}: no variable {path!r}")
        return self.instances[instance].variables[name]

    def find(self, name: str) -> list[Variable]:
        """Recorded variables whose name (without the instance) is `name`."""
        return [v for v in self.record if v.name == name]


def stepping_order(instances: dict[str, Instance], connections) -> tuple[str, ...]:
    """Instances in the order of the connection graph: every instance after those driving it.

    Where the graph has a loop, the first instance of the loop in file order goes first
    (it gets the others' outputs of the previous communication point).
    """
    feeds = {name: set() for name in instances}
    for c in connections:
        feeds[c.target.instance].add(c.source.instance)
    order: list[str] = []
    remaining = list(instances)
    while remaining:
        ready = [n for n in remaining if feeds[n] <= set(order)]
        chosen = ready[0] if ready else remaining[0]
        order.append(chosen)
        remaining.remove(chosen)
    return tuple(order)
