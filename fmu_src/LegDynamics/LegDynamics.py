"""LegDynamics.fmu: six muscle-driven one-joint legs and a body (docs/legs.md).

A thin wrapper over obbcpg.core.legs: the parameters, with their units and sources, are
the entries of models/legs.toml (declared through fmu.toml); every step is LegModel.step (fmi.plant.PlantSlave).
"""

from obbcpg.core import legs
from obbcpg.core.legs import UNITS
from obbcpg.fmi import plant, pythonfmu2


class LegDynamics(plant.PlantSlave, pythonfmu2.PythonFmu2Slave):
    """Flexor/extensor commands in [0, 1] -> hip angles, foot contacts, body speed and distance."""

    def start(self):
        params = legs.LegParams(**{name: getattr(self, name) for name in UNITS})
        self.model = legs.LegModel(params, self.start_time)
