"""The input schedule of a scenario: which inputs it sets, and their values over time.

One reading for every user -- the master sets the changes at their communication points,
the reference generator feeds the values in force to the exact models, the SSP export
and the Cross-Check input file write them as a time table. A change at communication
point n is in force for the step that starts at t_n and every step after it.
"""

from __future__ import annotations

import bisect
from typing import Any

from .system import Scenario, Variable


class InputSchedule:
    """The scheduled inputs of `scenario`, in the order they first appear in its schedule
    (made in time linear in the table's size, which the scenario bounds: MAX_SCHEDULE_VALUES)."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        column: dict[Variable, int] = {}  #: each variable's index in `variables`
        for change in scenario.schedule:
            for v, _ in change.values:
                column.setdefault(v, len(column))
        self.variables: tuple[Variable, ...] = tuple(column)
        current = [scenario.instances[v.instance].start_value(v) for v in self.variables]
        #: (time s, communication point, the values of `variables` in force from then on)
        self.rows: list[tuple[float, int, tuple[Any, ...]]] = [(scenario.start, 0, tuple(current))]
        for change in scenario.schedule:
            for v, value in change.values:
                current[column[v]] = value
            self.rows.append((change.time, change.point, tuple(current)))
        self._points = [point for _, point, _ in self.rows]

    def __bool__(self) -> bool:
        return bool(self.variables)

    def at(self, point: int) -> dict[str, Any]:
        """`instance.variable` -> value in force for the step that starts at communication point `point`."""
        values = self.rows[max(bisect.bisect_right(self._points, point) - 1, 0)][2]
        return {v.path: value for v, value in zip(self.variables, values)}

    def inputs_of(self, instance: str, point: int) -> dict[str, Any]:
        """Every input of one instance (connected or not) at point `point`: its start value,
        or the schedule's value in force (connections are the caller's to apply)."""
        inst = self.scenario.instances[instance]
        values = {v.name: inst.start_value(v) for v in inst.inputs()}
        for path, value in self.at(point).items():
            name, _, variable = path.partition(".")
            if name == instance:
                values[variable] = value
        return values

    def changes_of(self, variable: Variable) -> tuple[list[float], list[Any]]:
        """(times, values) of one scheduled variable: its start value, then each value it is set to."""
        k = self.variables.index(variable)
        times, values = [], []
        for t, _, row in self.rows:
            if not values or row[k] != values[-1] or t == self.scenario.start:
                times.append(t)
                values.append(row[k])
        return times, values
