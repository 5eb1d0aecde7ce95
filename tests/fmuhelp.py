"""Test helpers: drive an FMU through fmpy's low-level API and collect its log."""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy import calloc, free
from fmpy.logging import addLoggerProxy
from ctypes import byref

#: Physics options (MujocoHexapod parameters) each refused, and the message that names it: the
#: same from core.mujoco_body and from the native FMU.
BAD_PHYSICS_OPTIONS = [
    ({"physics_step": 0.0}, "physics_step = 0.0: must be a finite number of seconds > 0"),
    ({"physics_step": float("inf")}, "physics_step = inf: must be a finite number of seconds > 0"),
    ({"solver_iterations": 0}, "solver_iterations = 0: must be an integer >= 1"),
    ({"solver_tolerance": -1e-9}, "solver_tolerance = -1e-09: must be a finite number >= 0"),
    ({"friction": 0.0}, "friction = 0.0: must be a finite number > 0"),
    # past MuJoCo's limits (docs/physics.md): the least outside each
    ({"physics_step": 0.0010000000000000002}, "physics_step = 0.0010000000000000002: at most 0.001 s (half the "
                                               "contacts' time constant; MuJoCo is unstable past it)"),
    ({"physics_step": 0.5}, "physics_step = 0.5: at most 0.001 s (half the contacts' time constant; MuJoCo is "
                            "unstable past it)"),
    ({"solver_iterations": 100001}, "solver_iterations = 100001: at most 100000 (the work one step may do)"),
    ({"solver_iterations": 2**31 - 1}, "solver_iterations = 2147483647: at most 100000 (the work one step may do)"),
    ({"friction": 9.999999999999999e-06}, "friction = 9.999999999999999e-06: must lie in [1e-05, 5.0] (MuJoCo is "
                                          "unstable outside)"),
    ({"friction": 5.000000000000001}, "friction = 5.000000000000001: must lie in [1e-05, 5.0] (MuJoCo is unstable "
                                      "outside)"),
    ({"friction": 1e300}, "friction = 1e+300: must lie in [1e-05, 5.0] (MuJoCo is unstable outside)"),
]
#: The limits themselves, which start (and step h = 0.001 s, the most work at 100000 iterations).
EDGE_PHYSICS_OPTIONS = [{"physics_step": 0.001, "solver_iterations": 100000, "solver_tolerance": 0.0, "friction": 5.0},
                        {"physics_step": 0.001, "solver_iterations": 1, "solver_tolerance": 0.0, "friction": 1e-5}]


class Instance:
    """One instantiated, initialised co-simulation FMU with name-based get/set and a log."""

    def __init__(self, unzipdir: str, md, name: str, start: dict | None = None):
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.log: list[tuple[int, str]] = []

        def logger(env, instance, status, category, message):
            self.log.append((status, message.decode()))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self._callbacks))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for key, value in (start or {}).items():
            self.set(key, value)
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        v = self.vars[name]
        setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                  "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[v.type]
        setter([v.valueReference], [value])

    def get(self, name):
        v = self.vars[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[v.type]
        return getter([v.valueReference])[0]

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@contextmanager
def extracted(fmu: Path):
    """The FMU unzipped to a temporary folder, removed afterwards; yields (folder, model description)."""
    folder = extract(str(fmu))
    try:
        yield folder, read_model_description(str(fmu))
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def refused_initialisation(fmu: Path, start: dict, step: float) -> tuple[list[str], list[str]]:
    """Initialise with bad `start` values, then try one doStep (it must be discarded).
    Returns (errors logged during initialisation, errors logged by the refused doStep)."""
    import pytest
    from fmpy.fmi1 import FMICallException

    with extracted(fmu) as (folder, md):
        inst = Instance(folder, md, "bad", start)
        at_init = [m for status, m in inst.log if status == 3]
        with pytest.raises(FMICallException, match=r"fmi2DoStep failed with status 2 \(discard\)"):
            inst.fmu.doStep(0.0, step)
        refused = [m for status, m in inst.log if status == 3][len(at_init):]
        inst.free()
    return at_init, refused


class Plant:
    """A body FMU the CPG drives (LegDynamics, MujocoHexapod): the twelve commands set at once, the
    outputs `outputs` read at once, its own clock."""

    def __init__(self, folder, md, outputs, name="legs", start=None):
        from obbcpg.core.legs import COMMANDS

        self.inst = Instance(folder, md, name, start)
        self.fmu, self.log = self.inst.fmu, self.inst.log
        self.in_vr = [self.inst.vars[n].valueReference for n in COMMANDS]
        self.out_vr = [self.inst.vars[n].valueReference for n in outputs]
        self.t = 0.0

    def outputs(self):
        import numpy as np

        return np.array(self.fmu.getReal(self.out_vr))

    def step(self, h, commands):
        self.fmu.setReal(self.in_vr, [float(c) for c in commands])
        self.fmu.doStep(self.t, h)
        self.t += h

    def replays(self, future) -> list:
        """future() (the outputs of some steps from now on) three times: as it comes, after
        setFMUstate of the state saved now, after setFMUstate of that state deserialised from its bytes."""
        saved, t = self.fmu.getFMUstate(), self.t
        serialised = self.fmu.serializeFMUstate(saved)
        runs = []
        for restore in (lambda: None, lambda: self.fmu.setFMUstate(saved),
                        lambda: self.fmu.setFMUstate(self.fmu.deSerializeFMUstate(serialised))):
            restore()
            self.t = t
            runs.append(future())
        self.fmu.freeFMUstate(saved)
        return runs

    def refused_command(self, good, name: str, value: float) -> str:
        """After a step of 0.05 s with commands `good`, a step with command `name` = `value` is
        refused with one error line and the state kept, and the next good step goes on; the line."""
        import numpy as np
        import pytest
        from fmpy.fmi1 import FMICallException
        from obbcpg.core.legs import COMMANDS

        self.step(0.05, good)
        before = self.outputs()
        bad = np.array(good, dtype=float)
        bad[COMMANDS.index(name)] = value
        with pytest.raises(FMICallException):
            self.step(0.01, bad)
        errors = [m for status, m in self.log if status == 3]
        assert len(errors) == 1 and "\n" not in errors[0], self.log
        assert np.array_equal(self.outputs(), before)  # refused whole: state kept
        self.step(0.01, good)  # and the instance goes on
        return errors[0]

    def free(self):
        self.inst.free()


@contextmanager
def plants(fmu: Path, outputs):
    """The body FMU `fmu` extracted; yields make(name="legs", start=None) -> a new Plant reading
    `outputs`. Every Plant made is freed, then the folder removed."""
    with extracted(fmu) as (folder, md):
        made = []

        def make(name="legs", start=None):
            made.append(Plant(folder, md, outputs, name, start))
            return made[-1]
        try:
            yield make
        finally:
            for instance in made:
                instance.free()
