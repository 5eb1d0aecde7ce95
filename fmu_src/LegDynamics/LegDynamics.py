"""LegDynamics.fmu: six muscle-driven one-joint legs and a body (docs/legs.md).

A thin wrapper over obbcpg.core.legs: the parameters, with their units and sources, are
the entries of models/legs.toml (declared through fmu.toml); every step is LegModel.step.
"""

from obbcpg.core import legs
from obbcpg.core.legs import COMMANDS, UNITS
from obbcpg.fmi import pythonfmu2


class LegDynamics(pythonfmu2.PythonFmu2Slave):
    """Flexor/extensor commands in [0, 1] -> hip angles, foot contacts, body speed and distance."""

    def start(self):
        params = legs.LegParams(**{name: getattr(self, name) for name in UNITS})
        self.model = legs.LegModel(params, self.start_time)

    def advance(self, t, h):
        self.model.step(t, h, {name: getattr(self, name) for name in COMMANDS})

    def publish(self):
        for name, value in self.model.outputs().items():
            setattr(self, name, value)

    def model_state(self):
        return self.model.get_state()

    def restore_model(self, state):
        self.model.set_state(state)
