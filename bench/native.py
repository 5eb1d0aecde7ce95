"""The native flavour against the Python flavour: what `bench/run.py` measures of it.

- `do_step_costs`: each FMU's doStep alone, the binary's own fmi2DoStep / fmi3DoStep called
  through ctypes with the scenarios' step h = 0.01 s (a CPG update every tenth step at
  update_period 0.1 s; ten 1 ms internal steps of the legs), microseconds per call.
The whole hexapod_transitions runs on the native FMUs (our master with FMI 2 and FMI 3,
fmpy's simulate_ssp with FMI 2) are interleaved with run.py's own runs on the Python FMUs.
"""

from __future__ import annotations

import ctypes
import tempfile
import time
from pathlib import Path

from obbcpg.cosim.scenario import flavour_fmu

NAMES = ("ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics")
H = 0.01  #: communication step of every scenario (s)
#: The scenario flavours run.py compares (obbcpg run --fmus).
FLAVOURS = ("native-fmi2", "native-fmi3")


def built(fmus: Path) -> bool:
    """Whether the native flavour of every FMU is in `fmus` (not without a C compiler)."""
    return all(flavour_fmu(fmus / f"{n}.fmu", f).is_file() for n in NAMES for f in FLAVOURS)


def do_step_costs(fmus: Path, steps: int, repeats: int) -> dict[str, dict[str, list[float]]]:
    """FMU name -> flavour (python and FLAVOURS) -> us per doStep, one value per repeat; the
    Python flavour takes a twentieth of the steps (it is that much slower), interleaved."""
    out = {name: {f: [] for f in ("python", *FLAVOURS)} for name in NAMES}
    for _ in range(repeats):
        for name in NAMES:
            for flavour, samples in out[name].items():
                n = max(steps // 20, 50) if flavour == "python" else steps
                samples.append(do_step_cost(flavour_fmu(fmus / f"{name}.fmu", flavour), name, n))
    return out


def _open(path: Path, folder: Path):
    from fmpy import extract, read_model_description

    md = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(folder))
    identifier = md.coSimulation.modelIdentifier
    if md.fmiVersion == "2.0":
        from fmpy.fmi2 import FMU2Slave

        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=identifier, instanceName="bench")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.set_real = slave.setReal
    else:
        from fmpy.fmi3 import FMU3Slave

        slave = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped, modelIdentifier=identifier,
                          instanceName="bench")
        slave.instantiate()
        slave.enterInitializationMode(startTime=0.0)
        slave.set_real = slave.setFloat64
    return slave, int(md.fmiVersion[0]), {v.name: v.valueReference for v in md.modelVariables}


def do_step_cost(path: Path, name: str, steps: int) -> float:
    """Microseconds per doStep of FMU `name` at `path` (either flavour, FMI 2 or 3), h = H."""
    with tempfile.TemporaryDirectory() as folder:
        slave, version, vrs = _open(path, Path(folder))
        if name != "LegDynamics":
            slave.set_real([vrs["update_period"]], [0.1])
        slave.exitInitializationMode()
        if name == "LegDynamics":  # two legs commanded: the limits and the latch have work to do
            slave.set_real([vrs["flexor_L1"], vrs["extensor_R1"]], [1.0, 1.0])
        component = slave.component
        if version == 2:
            step, tail = slave.dll.fmi2DoStep, ()
        else:
            step = slave.dll.fmi3DoStep
            tail = tuple(ctypes.byref(x) for x in (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(),
                                                    ctypes.c_double()))
        begin = time.perf_counter()
        for k in range(steps):
            if step(component, k * H, H, 1, *tail) > 1:
                raise RuntimeError(f"{path}: doStep failed at step {k}")
        elapsed = time.perf_counter() - begin
        slave.terminate()
        slave.freeInstance()
    return elapsed / steps * 1e6
