"""How the master reaches an FMU: one small adapter per FMI version, over fmpy.

fmpy loads the binary and serves the set-up calls (instantiate, setupExperiment,
start values, initialisation, terminate, free). The hot path -- doStep and the batched
get and set of one value type -- goes straight to the binary's own FMI functions, which
the adapter looks up by their standard names in the loaded library, so the master
needs nothing of fmpy's internals.
"""

from __future__ import annotations

import ctypes
import struct
import sys
from pathlib import Path
from typing import Any, Callable

#: C type of one value of each FMI 2 type the master moves.
C_TYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


#: The binaries/ folder of this platform (FMI 2.0 names).
PLATFORM = {"linux": "linux64", "darwin": "darwin64", "win32": "win64"}.get(sys.platform, sys.platform)
_SUFFIX = {"linux64": ".so", "darwin64": ".dylib", "win64": ".dll"}


def check_extracted(folder: Path, model_identifier: str, where: str) -> None:
    """ValueError (naming `where`) when an extracted FMU would crash the host as it loads:
    no binary for this platform, an ELF binary cut short (loading it raises SIGBUS), or a
    PythonFMU whose script is missing or does not compile (pythonfmu 0.7.0 then crashes)."""
    binary = folder / "binaries" / PLATFORM / f"{model_identifier}{_SUFFIX.get(PLATFORM, '')}"
    if not binary.is_file():
        raise ValueError(f"{where}: no binary for {PLATFORM} (binaries/{PLATFORM}/{binary.name} is missing)")
    problem = _elf_problem(binary.read_bytes()) if PLATFORM == "linux64" else None
    if problem:
        raise ValueError(f"{where}: binaries/{PLATFORM}/{binary.name} is not a loadable library ({problem})")
    module_file = folder / "resources" / "slavemodule.txt"
    if module_file.is_file():  # a PythonFMU: the script it names must be there and compile
        module = module_file.read_text(errors="replace").strip()
        script = folder / "resources" / f"{module}.py"
        if not module or not script.is_file():
            raise ValueError(f"{where}: resources/slavemodule.txt names {module!r}, but resources/{module}.py "
                             f"is missing")
        try:
            compile(script.read_bytes(), str(script), "exec")
        except (SyntaxError, ValueError) as error:
            raise ValueError(f"{where}: resources/{module}.py does not compile ({error})") from None


def _elf_problem(data: bytes) -> str | None:
    """Why `data` is no whole 64-bit little-endian ELF file (every segment and the section table
    within the file), or None."""
    if data[:4] != b"\x7fELF":
        return "no ELF header"
    if len(data) < 64 or data[4:6] != b"\x02\x01":
        return f"{len(data)} bytes, no 64-bit little-endian ELF header"
    shoff, = struct.unpack_from("<Q", data, 40)
    phoff, = struct.unpack_from("<Q", data, 32)
    phentsize, phnum, shentsize, shnum = struct.unpack_from("<HHHH", data, 54)
    if phoff + phnum * phentsize > len(data) or shoff + shnum * shentsize > len(data):
        return f"cut short: {len(data)} bytes, its tables reach beyond"
    for i in range(phnum):
        offset, filesz = struct.unpack_from("<QxxxxxxxxxxxxxxxxQ", data, phoff + i * phentsize + 8)
        if offset + filesz > len(data):
            return f"cut short: {len(data)} bytes, segment {i} ends at byte {offset + filesz}"
    return None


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
