"""LegDynamics.fmu: six muscle-driven one-joint legs and a body (docs/legs.md).

A thin wrapper over obbcpg.core.legs: the parameters, with their units and sources, are
the entries of models/legs.toml (declared through fmu.toml); fmi.plant.PlantSlave builds
the LegModel its kind names (fmi.kinds) and steps it.
"""

from obbcpg.fmi import plant, pythonfmu2


class LegDynamics(plant.PlantSlave, pythonfmu2.PythonFmu2Slave):
    """Flexor/extensor commands in [0, 1] -> hip angles, foot contacts, body speed and distance."""
