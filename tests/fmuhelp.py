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
