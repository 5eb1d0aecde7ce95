"""The physical plant (MujocoHexapod.fmu) against the simple legs: what `bench/run.py` measures of it.

- `do_step_costs`: us per doStep of LegDynamics and MujocoHexapod, called as our master calls
  it (native.do_step_cost: h = 0.01 s, L1's flexor and R1's extensor on), for the Python
  flavour and for every native flavour of MujocoHexapod that is built (FMI 2 and 3, once
  its C model exists: `flavour_fmu` finds build/native/fmi*/MujocoHexapod.fmu);
- `real_time_factors`: simulated over wall time of mujoco_transitions run by our master
  (Gauss-Seidel, as the scenario says), per flavour built.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

from native import FLAVOURS, do_step_cost
from obbcpg.cosim.master import Master
from obbcpg.cosim.locate import flavour_fmu
from obbcpg.cosim.scenario import load_scenario

NAMES = ("LegDynamics", "MujocoHexapod")
SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "mujoco_transitions.toml"


def flavours(fmus: Path) -> list[str]:
    """python, and the native flavours of MujocoHexapod that are built."""
    return ["python"] + [f for f in FLAVOURS if flavour_fmu(fmus / "MujocoHexapod.fmu", f).is_file()]


def do_step_costs(fmus: Path, steps: int, repeats: int) -> dict[str, dict[str, list[float]]]:
    """FMU name -> flavour -> us per doStep, one value per repeat (interleaved)."""
    out = {name: {f: [] for f in (["python"] if name == "LegDynamics" else flavours(fmus))} for name in NAMES}
    for _ in range(repeats):
        for name in NAMES:
            for flavour, samples in out[name].items():
                samples.append(do_step_cost(flavour_fmu(fmus / f"{name}.fmu", flavour), name, steps))
    return out


def real_time_factors(fmus: Path, folder: Path, stop: float | None) -> dict[str, float]:
    """Flavour -> simulated seconds per wall-clock second of mujoco_transitions (cut to `stop` s,
    its transitions at a third and two thirds of it, when given)."""
    text = compressed(SCENARIO.read_text(), stop)
    path = folder / "mujoco_transitions_bench.toml"
    path.write_text(re.sub(r'^fmu = "(\w+)"$', rf'fmu = "{fmus.resolve()}/\1.fmu"', text, flags=re.MULTILINE))
    out = {}
    for flavour in flavours(fmus):
        scenario = load_scenario(path, fmus=flavour)
        begin = time.perf_counter()
        with Master(scenario, log=None) as master:
            master.run()
        out[flavour] = (scenario.stop - scenario.start) / (time.perf_counter() - begin)
    return out


def compressed(text: str, stop: float | None) -> str:
    """A transitions scenario's text (0-60 s, changes at 20 and 40 s) cut to `stop` s, its changes at
    a third and two thirds of it; unchanged for None."""
    if stop is None:
        return text
    text = text.replace("stop = 60.0", f"stop = {stop!r}")
    return text.replace("time = 20.0", f"time = {stop / 3!r}").replace("time = 40.0", f"time = {2 * stop / 3!r}")


def report_lines(costs: dict, factors: dict[str, float], median) -> list[str]:
    """The section of bench/results.md."""
    legs = median(costs["LegDynamics"]["python"])
    lines = ["", "## 8. The physical plant: MujocoHexapod against LegDynamics", "",
             "| FMU, flavour | us per doStep (h = 0.01 s) | / LegDynamics (Python) |", "|---|---|---|",
             f"| LegDynamics, python | {legs:.1f} | 1 |"]
    for flavour, samples in costs["MujocoHexapod"].items():
        value = median(samples)
        lines.append(f"| MujocoHexapod, {flavour} (20 MuJoCo steps of 0.5 ms) | {value:.1f} | {value / legs:.1f}x |")
    lines += ["", "| mujoco_transitions, our master | real-time factor (simulated s / wall s) |", "|---|---|"]
    lines += [f"| {flavour} flavour | {factor:.2f} |" for flavour, factor in factors.items()]
    if len(factors) == 1:
        lines += ["", "The native MujocoHexapod is not built here: its rows appear once build/native/fmi2/ and "
                  "fmi3/ hold it (bench/physics.py finds them)."]
    return lines
