"""MujocoHexapod.fmu: the CPG's commands walk a physical hexapod in MuJoCo (docs/physics.md).

A thin wrapper over obbcpg.core.mujoco_body: the body is the MJCF file the FMU carries
(models/mujoco_hexapod.xml, named by the manifest's `mjcf`); fmi.plant.PlantSlave builds
the MujocoBody its kind names (fmi.kinds) and steps it.
Needs the `mujoco` package (3.17.0) in the importing Python.
"""

from obbcpg.fmi import plant, pythonfmu2


class MujocoHexapod(plant.PlantSlave, pythonfmu2.PythonFmu2Slave):
    """Flexor/extensor commands in [0, 1] -> MuJoCo contacts, joint angles, body pose, margin and energy."""

    STEP, STEPS = "physics_step", "physics steps"
