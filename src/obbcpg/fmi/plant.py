"""The model side of a body FMU the CPG drives (LegDynamics, MujocoHexapod): the twelve
flexor/extensor commands in, the model's outputs out (see `slave`)."""

from __future__ import annotations

from typing import Any

from ..core.legs import COMMANDS
from .slave import Slave


class PlantSlave(Slave):
    """A body the CPG drives (LegDynamics, MujocoHexapod): `start()` builds `self.model`, which
    steps with the twelve commands (`step(t, h, commands)`) and has `outputs()`, `get_state()`
    and `set_state(state)`."""

    def advance(self, t: float, h: float) -> None:
        self.model.step(t, h, {name: getattr(self, name) for name in COMMANDS})

    def publish(self) -> None:
        for name, value in self.model.outputs().items():
            setattr(self, name, value)

    def model_state(self) -> Any:
        return self.model.get_state()

    def restore_model(self, state: Any) -> None:
        self.model.set_state(state)
