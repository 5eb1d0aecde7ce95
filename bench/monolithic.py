"""The monolithic baseline: a HexapodCpg + LegDynamics scenario as one in-process Python loop.

The same model core as the FMUs (`obbcpg.core.fast.FastCpg` on the network of
models/hexapod.toml, `obbcpg.core.legs.LegModel`), stepped directly with no FMI in between,
with the coupling of our Jacobi master with `initial_exchange = false` (what fmpy's SSP
master does): over the step from t_n the legs hold the CPG's outputs at t_n (their start
values, 0, for the first step), and the CPG performs the updates k with
t_n < k * update_period <= t_n+1 under the inputs in force from t_n. Schedule changes
act from their communication point on. It records what the co-simulation records of
the two instances, every communication step, so the two traces can be compared bit for bit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from obbcpg.core import network
from obbcpg.core.fast import FastCpg
from obbcpg.core.timing import last_update_within
from obbcpg.core.legs import COMMANDS, LEGS, OUTPUTS, UNITS, LegModel, load_leg_params
from obbcpg.cosim.system import Scenario

REPO = Path(__file__).resolve().parents[1]
HEXAPOD = REPO / "models" / "hexapod.toml"
#: Recorded columns, without the instance prefix: the CPG's outputs (the commands), then the legs'.
CPG_COLUMNS = COMMANDS
LEG_COLUMNS = OUTPUTS


@dataclass
class Monolithic:
    """A recorded monolithic run: `values[row, column]`, row n after communication step n (row 0: the start)."""

    names: tuple[str, ...]  #: `instance.variable`, as the co-simulation names them
    values: np.ndarray
    seconds: float  #: wall time of the stepping loop alone (s)
    core_seconds: dict[str, float] | None = None  #: with timers on: wall time in each core and in recording (s)


def instances(scenario: Scenario) -> tuple[str, str]:
    """(cpg, legs) instance names; ValueError when the scenario is not HexapodCpg + LegDynamics."""
    by_model = {inst.model_name: name for name, inst in scenario.instances.items()}
    if set(by_model) != {"HexapodCpg", "LegDynamics"} or len(scenario.instances) != 2:
        raise ValueError(f"{scenario.path}: the monolithic loop runs one HexapodCpg and one LegDynamics "
                         f"(found {', '.join(sorted(by_model))})")
    return by_model["HexapodCpg"], by_model["LegDynamics"]


def run(scenario: Scenario, timers: bool = False) -> Monolithic:
    """Run the scenario as one loop; `timers` also measures the time inside each core (slower)."""
    cpg_name, legs_name = instances(scenario)
    cpg_inst, legs_inst = scenario.instances[cpg_name], scenario.instances[legs_name]
    inputs = {v.name: cpg_inst.start_value(v) for v in cpg_inst.variables.values()
              if v.causality in ("parameter", "input")}
    changes = {c.point: [(v.name, value) for v, value in c.values] for c in scenario.schedule}
    if any(v.instance != cpg_name for c in scenario.schedule for v, _ in c.values):
        raise ValueError(f"{scenario.path}: the monolithic loop schedules CPG inputs only")

    net = network.load(HEXAPOD)
    preset = net.preset(inputs["gait"])
    cpg = FastCpg(net.topology, net.reversibilities({"flexor": inputs["r_flexor"], "extensor": inputs["r_extensor"]}),
                  preset.potentials)
    period = inputs["update_period"]
    leg_values = {v.name: value for v, value in legs_inst.parameters if v.name in UNITS}
    legs = LegModel(load_leg_params(REPO / "models" / "legs.toml").replace(**leg_values), scenario.start)
    neurons = [net.flexor[leg] for leg in LEGS] + [net.extensor[leg] for leg in LEGS]

    names = tuple(f"{cpg_name}.{c}" for c in CPG_COLUMNS) + tuple(f"{legs_name}.{c}" for c in LEG_COLUMNS)
    values = np.empty((scenario.steps + 1, len(names)))
    cpg_out = [float(cpg.v[i]) for i in neurons]
    commands = dict.fromkeys(COMMANDS, 0.0)  # Jacobi without initial exchange: start values first
    in_cpg = in_legs = in_record = 0.0
    clock = time.perf_counter

    def record(row):
        values[row] = cpg_out + list(legs.outputs().values())

    record(0)
    start, h = scenario.start, scenario.step
    began = clock()
    for n in range(scenario.steps):
        t = start + n * h
        for name, value in changes.get(n, ()):
            inputs[name] = value
        if n > 0:
            commands = dict(zip(COMMANDS, cpg_out))
        t0 = clock() if timers else 0.0
        last = last_update_within(t + h, period)
        if last > cpg.k:
            r = net.reversibilities({"flexor": inputs["r_flexor"] + inputs["s_flexor"] * inputs["dr_flexor"],
                                     "extensor": inputs["r_extensor"] + inputs["s_extensor"] * inputs["dr_extensor"]})
            for _ in range(last - cpg.k):
                cpg.step(r)
            v = cpg.v
            cpg_out = [float(v[i]) for i in neurons]
        if timers:
            t1 = clock()
            in_cpg += t1 - t0
        legs.step(t, h, commands)
        if timers:
            t2 = clock()
            in_legs += t2 - t1
        record(n + 1)
        if timers:
            in_record += clock() - t2
    seconds = clock() - began
    return Monolithic(names, values, seconds, {"cpg": in_cpg, "legs": in_legs, "record": in_record} if timers else None)


def differences(mono: Monolithic, cosim) -> list[str]:
    """Columns where a co-simulation `Result` differs from the monolithic run (empty: identical bit for bit)."""
    out = []
    for c, name in enumerate(mono.names):
        theirs = cosim.column(name)
        if theirs.shape != mono.values[:, c].shape or not np.array_equal(theirs, mono.values[:, c]):
            out.append(name)
    return out
