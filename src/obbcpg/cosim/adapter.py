"""How the master reaches an FMU: one small adapter per FMI version, over fmpy.

fmpy loads the binary and serves the set-up calls (instantiate, setupExperiment,
start values, initialisation, terminate, free). The hot path -- doStep and the batched
get and set of one value type -- goes straight to the binary's own FMI functions, which
the adapter looks up by their standard names in the loaded library, so the master
needs nothing of fmpy's internals.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any, Callable

#: C type of one value of each FMI 2 type the master moves.
C_TYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


class Fmi2Adapter:
    """One FMI 2.0 co-simulation instance of an extracted FMU."""

    GET = {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean"}
    SET = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean"}

    def __init__(self, folder: Path, guid: str, model_identifier: str, instance_name: str):
        from fmpy.fmi2 import FMU2Slave

        self.name = instance_name
        self.fmu = FMU2Slave(guid=guid, unzipDirectory=str(folder), modelIdentifier=model_identifier,
                             instanceName=instance_name)
        self.component = None  #: the fmi2Component, once instantiated

    def function(self, name: str) -> Callable[..., int]:
        """The binary's FMI function `name` (fmpy has set its argument and result types)."""
        return getattr(self.fmu.dll, name)

    def getter(self, kind: str) -> Callable[..., int]:
        """fmi2GetX(component, vr[], n, values[]) of value type `kind`."""
        return self.function(self.GET[kind])

    def setter(self, kind: str) -> Callable[..., int]:
        """fmi2SetX(component, vr[], n, values[]) of value type `kind`."""
        return self.function(self.SET[kind])

    @property
    def do_step(self) -> Callable[..., int]:
        """fmi2DoStep(component, t, h, noSetFMUStatePriorToCurrentPoint)."""
        return self.function("fmi2DoStep")

    # -- set-up and tear-down (fmpy raises on a failing status) ----------------------------
    def instantiate(self, callbacks) -> None:
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self.component = self.fmu.component

    def setup_experiment(self, start: float, stop: float) -> None:
        self.fmu.setupExperiment(startTime=start, stopTime=stop)

    def set_start(self, kind: str, value_reference: int, value: Any) -> None:
        """Set one start value of type Real, Integer, Enumeration, Boolean or String."""
        vr = [value_reference]
        if kind == "Real":
            self.fmu.setReal(vr, [value])
        elif kind in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [value])
        elif kind == "Boolean":
            self.fmu.setBoolean(vr, [value])
        else:
            self.fmu.setString(vr, [value])

    def enter_initialization(self) -> None:
        self.fmu.enterInitializationMode()

    def exit_initialization(self) -> None:
        self.fmu.exitInitializationMode()

    def terminate(self) -> None:
        self.function("fmi2Terminate")(self.component)

    def free(self) -> None:
        """Free the instance (if any) and unload the binary; never raises."""
        for call in ((lambda: self.function("fmi2FreeInstance")(self.component)) if self.component else None,
                     self.fmu.freeLibrary):
            if call is None:
                continue
            try:
                call()
            except Exception:  # noqa: BLE001 -- tear-down goes on
                pass
        self.component = None
