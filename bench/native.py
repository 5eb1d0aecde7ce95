"""The native flavour against the Python flavour: what `bench/run.py` measures of it.

- `do_step_costs`: each FMU's doStep alone, the binary's own fmi2DoStep / fmi3DoStep called
  as our master calls it (the adapter's step) with the scenarios' step h = 0.01 s (a CPG
  update every tenth step at update_period 0.1 s; ten 1 ms internal steps of the legs),
  microseconds per call.
The whole hexapod_transitions runs on the native FMUs (our master with FMI 2 and FMI 3,
fmpy's simulate_ssp with FMI 2) are interleaved with run.py's own runs on the Python FMUs.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

from obbcpg.cosim.adapter import Fmi2Adapter, Fmi3Adapter
from obbcpg.cosim.locate import flavour_fmu
from obbcpg.cosim.scenario import load_scenario

NAMES = ("ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics")
H = 0.01  #: communication step of every scenario (s)
#: The scenario flavours run.py compares (obbcpg run --fmus).
FLAVOURS = ("native-fmi2", "native-fmi3")


def built(fmus: Path) -> bool:
    """Whether the native flavour of every FMU is in `fmus` (not without a C compiler)."""
    return all(flavour_fmu(fmus / f"{n}.fmu", f).is_file() for n in NAMES for f in FLAVOURS)


def do_step_costs(fmus: Path, steps: int, repeats: int) -> dict[str, dict[str, list[float]]]:
    """FMU name -> flavour (python and FLAVOURS) -> us per doStep, one value per repeat; the
    Python flavour takes a tenth of the steps (each takes up to 40 times as long), interleaved."""
    out = {name: {f: [] for f in ("python", *FLAVOURS)} for name in NAMES}
    for _ in range(repeats):
        for name in NAMES:
            for flavour, samples in out[name].items():
                n = max(steps // 10, 50) if flavour == "python" else steps
                samples.append(do_step_cost(flavour_fmu(fmus / f"{name}.fmu", flavour), name, n))
    return out


def do_step_cost(path: Path, name: str, steps: int) -> float:
    """Microseconds per doStep of FMU `name` at `path` (either flavour, FMI 2 or 3), h = H, called
    as our master calls it (the adapter's step)."""
    from fmpy import extract

    with tempfile.TemporaryDirectory() as folder:
        scenario = load_scenario_of(path, name)
        inst = scenario.instances["fmu"]
        extract(str(path), unzipdir=folder)
        adapter = (Fmi3Adapter if inst.fmi_version == 3 else Fmi2Adapter)(Path(folder), inst.guid,
                                                                          inst.model_identifier, "bench")
        try:
            adapter.instantiate(None)
            adapter.setup_experiment(0.0, None)
            if "update_period" in inst.variables:  # a CPG
                adapter.set_start("Real", inst.variables["update_period"].value_reference, 0.1)
            adapter.enter_initialization()
            adapter.exit_initialization()
            if getattr(inst.variables.get("flexor_L1"), "causality", None) == "input":  # a body: two legs commanded
                for leg in ("flexor_L1", "extensor_R1"):
                    adapter.set_start("Real", inst.variables[leg].value_reference, 1.0)
            step = adapter.step_call()
            begin = time.perf_counter()
            for k in range(steps):
                if step(k * H, H) > 1:
                    raise RuntimeError(f"{path}: doStep failed at step {k}")
            elapsed = time.perf_counter() - begin
            adapter.terminate()
        finally:
            adapter.free()
    return elapsed / steps * 1e6


def load_scenario_of(path: Path, name: str):
    """A scenario of one instance `fmu` of the FMU file `path`, to read it as the master does."""
    with tempfile.TemporaryDirectory() as folder:
        scenario = Path(folder) / "one.toml"
        scenario.write_text(f'[experiment]\nstop = 0.01\nstep = 0.01\n[instances.fmu]\nfmu = "{path}"\n')
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # its inputs are not connected
            return load_scenario(scenario)
