"""The model side of a body FMU the CPG drives (LegDynamics, MujocoHexapod): the
flexor/extensor commands of its legs in, the model's outputs out (see `slave`)."""

from __future__ import annotations

from typing import Any

from ..core.body import Body
from ..core.timing import MAX_WORK_PER_STEP
from . import slave


class PlantSlave(slave.Slave):
    """A body the CPG drives (LegDynamics, MujocoHexapod): `start()` builds `self.model`, the
    core.body.Body its kind names, from the parameters and data files; it steps with the
    declaration's commands in fixed steps of the parameter named `STEP` (s)."""

    model: Body
    STEP = "internal_step"  #: the parameter giving the model's fixed step (s)
    STEPS = "internal steps"  #: what those steps are called in a refusal

    def start(self) -> None:
        d = self.declaration
        parameters = {v.name: getattr(self, v.name) for v in d.variables if v.causality == "parameter"}
        self.model = d.kind_entry.body_class().build(parameters, d.files(self.data_file), self.start_time)

    def advance(self, t: float, h: float) -> None:
        dt = getattr(self, self.STEP)
        if not h / dt <= MAX_WORK_PER_STEP + 0.5:
            raise slave.too_much_work(f"communication step h = {h!r} s", h / dt, f"{self.STEPS} of {self.STEP} = {dt!r} s")
        self.model.step(t, h, {name: getattr(self, name) for name in self.declaration.commands})

    def publish(self) -> None:
        # Every output is a plain instance attribute (Slave.declare): one update sets them all.
        vars(self).update(self.model.outputs())

    def model_state(self) -> Any:
        return self.model.get_state()

    def restore_model(self, state: Any) -> None:
        """The model's state, at the instance's start time and time (else nothing changes)."""
        if state.get("start_time") != self.start_time:
            raise ValueError(f"start_time = {state.get('start_time')!r}: the instance started at {self.start_time!r} s")
        before = self.model.get_state()
        self.model.set_state(state)
        span = MAX_WORK_PER_STEP * getattr(self, self.STEP)
        if not abs(self.model.time - self.time) <= slave.TIME_TOLERANCE * max(abs(self.time), span):
            self.model.set_state(before)
            raise ValueError(f"the model is at t = {self.model.time!r} s, the instance at t = {self.time!r} s")
