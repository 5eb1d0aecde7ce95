"""LegDynamics.fmu: six muscle-driven one-joint legs and a body (docs/legs.md).

A thin wrapper over obbcpg.core.legs: the parameters, with their units and sources, are
the entries of models/legs.toml (declared through fmu.toml); every step is LegModel.step.
"""

from obbcpg.core import legs
from obbcpg.core.legs import COMMANDS, UNITS
from obbcpg.core.timing import MAX_WORK_PER_STEP
from obbcpg.fmi import pythonfmu2, slave


class LegDynamics(pythonfmu2.PythonFmu2Slave):
    """Flexor/extensor commands in [0, 1] -> hip angles, foot contacts, body speed and distance."""

    def start(self):
        params = legs.LegParams(**{name: getattr(self, name) for name in UNITS})
        self.model = legs.LegModel(params, self.start_time)

    def advance(self, t, h):
        dt = self.model.params.internal_step
        if not h / dt <= MAX_WORK_PER_STEP + 0.5:
            raise slave.too_much_work(f"communication step h = {h!r} s", h / dt,
                                      f"internal steps of internal_step = {dt!r} s")
        self.model.step(t, h, {name: getattr(self, name) for name in COMMANDS})

    def publish(self):
        for name, value in self.model.outputs().items():
            setattr(self, name, value)

    def model_state(self):
        return self.model.get_state()

    def restore_model(self, state):
        """The legs' state, at the instance's start time and time."""
        if state.get("start_time") != self.start_time:
            raise ValueError(f"start_time = {state.get('start_time')!r}: the instance started at {self.start_time!r} s")
        before = self.model.get_state()
        self.model.set_state(state)
        if not abs(self.model.time - self.time) <= slave.TIME_TOLERANCE * max(abs(self.time), MAX_WORK_PER_STEP * self.model.params.internal_step):
            self.model.set_state(before)
            raise ValueError(f"the legs are at t = {self.model.time!r} s, the instance at t = {self.time!r} s")
