"""Reference traces of a scenario by the independent path, and `obbcpg refs` (docs/conformance.md).

No FMU, no fmpy, no co-simulation master: the CPGs are the exact rational core
(`simulate(..., exact=True)`: an OBB, paper Sections II.B and III.A-B; a network CPG such
as HexapodCpg or QuadrupedCpg, Section III.C, from its network file and presets), the legs
are `core.legs.LegModel` stepped by hand, a MuJoCo body is `core.mujoco_body.MujocoBody`
stepped by hand (the same MuJoCo calls, no FMI). Which model an instance holds, its signals and
its data files come from the FMU's declaration (fmu_src/<Name>/fmu.toml); only the
scenario's settings are read from its file. The coupling is rebuilt here from the written
contract (docs/design.md "Timing", docs/scenarios.md "The master"):

- communication point n is at t_n = start + n * step;
- CPG update k happens at t = k * update_period; after the step ending at t_n the CPG
  shows update K(n) = floor(t_n / update_period) (within a relative 1e-9), K(0) = 0;
- a schedule entry at t_p is in force for the step starting at t_p, so for the updates
  k with t_p < k * update_period; the updates of one step use the inputs in force at its
  start;
- the CPG's outputs are held over each step (written for each semantics of
  crosscheck.SEMANTICS when the scenario has connections): with Gauss-Seidel the legs' step from t_n
  gets the outputs at t_n+1 (update K(n+1)), with Jacobi those at t_n (update K(n)), or,
  without the initial exchange, the inputs' start values for the first step.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..core import transition
from ..core.legs import COMMANDS, UNITS, LegModel, load_leg_params
from ..core.mujoco_body import MujocoBody, PhysicsOptions
from ..core.network import load
from ..core.params import EdgeParams
from ..core.simulate import simulate
from ..core.timing import last_update_within
from ..core.topology import OBB
from ..cosim.schedule import InputSchedule
from ..cosim.system import Instance, Scenario
from ..fmi.catalog import declaration_of
from ..fmi.declarations import FmuDeclaration
from ..paths import DATA
from . import crosscheck
from .crosscheck import Files, Options, Table

#: Continuous signals are written every this many recorded points (plus at every change of
#: a discrete signal), which keeps the longest reference under 1 MB.
CONTINUOUS_EVERY = 2


def _parameter(inst: Instance, name: str):
    return inst.start_value(inst.variables[name])


def _cpg_run(scenario: Scenario, inst: Instance, r0: tuple, reversibilities_of) -> tuple[np.ndarray, dict[int, tuple]]:
    """(K(n) for n = 0..steps, {update k: per-neuron reversibilities in force from k on}).

    Update 0 is under the parameters' reversibilities r0; update k >= 1 under
    `reversibilities_of(inputs, t)`, from the inputs in force at the start of the step that
    performs it (ValueError when one is < 1: the FMU refuses that step)."""
    period = inst.update_period
    if not period > 0:
        raise ValueError(f"{scenario.path}: {inst.name}.update_period = {period!r}: must be > 0 s")
    K = [0] + [max(0, last_update_within(scenario.time(n), period)) for n in range(1, scenario.steps + 1)]
    schedule = InputSchedule(scenario)
    transitions, previous = {}, tuple(r0)
    for n in range(scenario.steps):
        if K[n + 1] > K[n]:
            values = schedule.inputs_of(inst.name, n)
            for k in range(K[n] + 1, K[n + 1] + 1):
                r = tuple(reversibilities_of(values, k * period))
                if r != previous:
                    transitions[k] = previous = r
    return np.array(K), transitions


def _obb_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration) -> tuple[np.ndarray, dict]:
    """An OBB: (K per point, outputs per update) from the exact OBB core."""
    r0 = (_parameter(inst, "r_i"), _parameter(inst, "r_j"))

    def in_force(x, t):
        r = (transition.in_force(r0[0], x["s_i"], x["dr_i"]), transition.in_force(r0[1], x["s_j"], x["dr_j"]))
        for name, value in zip(("r_i", "r_j"), r):
            if value < 1:
                raise ValueError(f"{scenario.path}: {inst.name}: effective {name} = {value} at t = {t:g} s; "
                                 f"a reversibility must be >= 1 (the FMU refuses the step)")
        return r

    K, transitions = _cpg_run(scenario, inst, r0, in_force)
    potentials = [(_parameter(inst, "M_i_start"), _parameter(inst, "M_j_start"))]
    trace = simulate(OBB, r0, potentials, int(K[-1]), transitions, exact=True)
    params = [EdgeParams.derive(int(a), int(b)) for a, b in trace.r]
    out = {
        "v_i": trace.v[:, 0].astype(float), "v_j": trace.v[:, 1].astype(float),
        "M_i": np.array([float(m[0][0]) for m in trace.exact_M]),
        "M_j": np.array([float(m[0][1]) for m in trace.exact_M]),
        "r_i_eff": trace.r[:, 0].astype(float), "r_j_eff": trace.r[:, 1].astype(float),
        "theta_i": np.array([float(p.theta_a) for p in params]), "theta_j": np.array([float(p.theta_b) for p in params]),
        "w_ij": np.array([float(p.w_ab) for p in params]), "w_ji": np.array([float(p.w_ba) for p in params]),
    }
    return K, out


def _network_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration) -> tuple[np.ndarray, dict]:
    """A network CPG: (K per point, outputs per update) from the exact network core and its preset."""
    net = load(DATA / declaration.network)
    preset = net.preset(_parameter(inst, "gait"))
    groups = {"flexor": _parameter(inst, "r_flexor"), "extensor": _parameter(inst, "r_extensor")}
    r0 = net.reversibilities(groups)

    def in_force(x, t):
        r = {g: transition.in_force(groups[g], *(x[n] for n in transition.signal_names(g))) for g in groups}
        for g, value in r.items():
            if value < 1:
                raise ValueError(f"{scenario.path}: {inst.name}: effective r_{g} = {value} at t = {t:g} s; "
                                 f"a reversibility must be >= 1 (the FMU refuses the step)")
        return net.reversibilities(r)

    K, transitions = _cpg_run(scenario, inst, r0, in_force)
    trace = simulate(net.topology, r0, preset.potentials, int(K[-1]), transitions, exact=True)
    out = {}
    for leg in net.legs:
        out[f"flexor_{leg}"] = trace.v[:, net.flexor[leg]].astype(float)
        out[f"extensor_{leg}"] = trace.v[:, net.extensor[leg]].astype(float)
    out["r_flexor_eff"] = trace.r[:, net.flexor[net.legs[0]]].astype(float)
    out["r_extensor_eff"] = trace.r[:, net.extensor[net.legs[0]]].astype(float)
    return K, out


def _leg_commands(scenario: Scenario, inst: Instance, cpgs: dict) -> list[dict[str, float]]:
    """The commands the leg model gets for each communication step, as the master passes
    them (module docstring): connected ones from the CPG, the others as scheduled."""
    connected = {c.target.name: c.source for c in scenario.connections if c.target.instance == inst.name}
    starts = {v.name: inst.start_value(v) for v in inst.inputs()}
    schedule = InputSchedule(scenario)
    seidel = scenario.algorithm == "gauss-seidel"
    out = []
    for n in range(scenario.steps):
        held = schedule.inputs_of(inst.name, n)
        commands = {}
        for name in COMMANDS:
            source = connected.get(name)
            if source is None:
                commands[name] = float(held[name])
            elif seidel or n > 0 or scenario.initial_exchange:
                K, values = cpgs[source.instance]
                commands[name] = float(values[source.name][K[n + 1] if seidel else K[n]])
            else:
                commands[name] = float(starts[name])  # Jacobi without the initial exchange
        out.append(commands)
    return out


def _legs_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration,
                  cpgs: dict) -> list[dict[str, float]]:
    """The leg model: its outputs at every communication point, stepped by hand with the
    commands the master would pass."""
    params = load_leg_params(DATA / declaration.leg_parameters)
    overrides = {v.name: value for v, value in inst.parameters if v.name in UNITS}
    model = LegModel(params.replace(**overrides) if overrides else params)
    out = [model.outputs()]
    for n, commands in enumerate(_leg_commands(scenario, inst, cpgs)):
        model.step(scenario.time(n), scenario.step, commands)
        out.append(model.outputs())
    return out


def _table_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration) -> list[dict[str, float]]:
    """A signal table: at each communication point t_n the row last listed at or before t_n
    (within a relative 1e-9 of max(|t_n|, step); at the start, of |t_0|), the first before
    its first time."""
    times = np.array(declaration.table.times)
    out = []
    for n in range(scenario.steps + 1):
        t = scenario.time(n)
        reach = t + 1e-9 * max(abs(t), scenario.step if n else 0.0)
        row = declaration.table.rows[max(int(np.searchsorted(times, reach, side="right")) - 1, 0)]
        out.append({v.name: float(value) for v, value in zip(declaration.variables, row)})
    return out


def _mujoco_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration,
                   cpgs: dict) -> list[dict[str, float]]:
    """A MuJoCo body: its outputs at every communication point, stepped by hand with the
    commands the master would pass (its physics options: the instance's parameters)."""
    options = PhysicsOptions(*(_parameter(inst, name) for name in
                               ("physics_step", "solver_iterations", "solver_tolerance", "friction")))
    model = MujocoBody(DATA / declaration.mjcf, options, scenario.start)
    out = [model.outputs()]
    for n, commands in enumerate(_leg_commands(scenario, inst, cpgs)):
        model.step(scenario.time(n), scenario.step, commands)
        out.append(model.outputs())
    return out


#: How the independent path computes each kind of model: CPGs, and the plants they drive.
_CPGS = {"obb": _obb_outputs, "network_cpg": _network_outputs}
_PLANTS = {"legs": _legs_outputs, "mujoco": _mujoco_outputs}


def _declarations(scenario: Scenario) -> dict[str, FmuDeclaration]:
    """Instance -> its FMU's declaration; ValueError for an FMU that is not one of ours, or a
    connection the reference path does not model."""
    found = {}
    for inst in scenario.instances.values():
        declaration = declaration_of(inst.model_name)
        if declaration is None:
            raise ValueError(f"{scenario.path}: instances.{inst.name}: {inst.model_name} is not an FMU of "
                             f"fmu_src/; the reference path models only those")
        found[inst.name] = declaration
    for c in scenario.connections:
        source, target = found[c.source.instance], found[c.target.instance]
        if source.kind not in _CPGS or target.kind not in _PLANTS:
            raise ValueError(f"{scenario.path}: {c.entry}: the reference path couples CPG outputs to leg-model "
                             f"inputs only ({c.source.path} is {source.model_name}, {c.target.path} is "
                             f"{target.model_name})")
    return found


def _cpg_outputs(scenario: Scenario, declarations: dict[str, FmuDeclaration]) -> dict:
    """Instance -> (K per point, outputs per update) of every CPG instance."""
    return {name: _CPGS[declarations[name].kind](scenario, inst, declarations[name])
            for name, inst in scenario.instances.items() if declarations[name].kind in _CPGS}


def leg_commands(scenario: Scenario, legs: str) -> list[dict[str, float]]:
    """The commands (flexor_*, extensor_*) leg instance `legs` gets in each communication step
    of the scenario, by the independent path and the scenario's master semantics."""
    declarations = _declarations(scenario)
    return _leg_commands(scenario, scenario.instances[legs], _cpg_outputs(scenario, declarations))


def reference_table(scenario: Scenario) -> Table:
    """Every reference signal the scenario records, at every recorded point (start included)."""
    declarations = _declarations(scenario)
    cpgs = _cpg_outputs(scenario, declarations)
    legs = {name: _PLANTS[declarations[name].kind](scenario, inst, declarations[name], cpgs)
            for name, inst in scenario.instances.items() if declarations[name].kind in _PLANTS}
    legs.update({name: _table_outputs(scenario, inst, declarations[name])  # outputs per point too
                 for name, inst in scenario.instances.items() if declarations[name].kind == "signal_table"})
    recorded = {v.path for v in scenario.record}
    points = np.arange(scenario.rows) * scenario.record_every
    names, columns = [], []
    for name, inst in scenario.instances.items():
        for signal in declarations[name].checks:
            if f"{name}.{signal}" not in recorded:
                continue
            names.append(f"{name}.{signal}")
            if name in cpgs:
                K, values = cpgs[name]
                columns.append(values[signal][K[points]])
            else:
                columns.append(np.array([legs[name][n][signal] for n in points]))
    if not names:
        raise ValueError(f"{scenario.path}: records none of the reference signals ({', '.join(sorted(recorded))})")
    time = np.array([scenario.time(int(n)) for n in points])
    return Table(tuple(names), time, np.column_stack(columns), f"reference of {scenario.path}")


def input_kinds(scenario: Scenario) -> dict[str, str]:
    """`instance.variable` -> kind of every scheduled input: Reals continuous, the rest discrete."""
    return {v.path: "continuous" if v.type == "Real" else "discrete" for v in InputSchedule(scenario).variables}


def decimate(table: Table, kinds_by_name: dict[str, str]) -> Table:
    """Keep the rows where a discrete or contact signal changes, the first and last, and every
    CONTINUOUS_EVERY-th row (all rows when there is no continuous signal)."""
    kinds = [kinds_by_name[n] for n in table.names]
    if "continuous" not in kinds:
        return table
    discrete = table.values[:, [i for i, k in enumerate(kinds) if k in ("discrete", "contact")]]
    rows = len(table.time)
    keep = np.arange(rows) % CONTINUOUS_EVERY == 0
    keep[[0, -1]] = True
    keep[1:] |= (discrete[1:] != discrete[:-1]).any(axis=1)
    return Table(table.names, table.time[keep], table.values[keep], table.source)


def input_table(scenario: Scenario) -> Table | None:
    """The scheduled inputs as a time table (None without a schedule): the start values at the
    start, a pair of rows (before, after) at each change, the last values at the stop."""
    schedule = InputSchedule(scenario)
    if not schedule:
        return None
    times, rows = [], []
    for (t, _, values), before in zip(schedule.rows, [None] + schedule.rows[:-1]):
        if before is not None:
            times.append(t)
            rows.append(before[2])
        times.append(t)
        rows.append(values)
    times.append(scenario.stop)
    rows.append(rows[-1])
    return Table(tuple(v.path for v in schedule.variables), np.array(times), np.array(rows, dtype=float),
                 f"inputs of {scenario.path}")


def write_references(scenario: Scenario, folder: str | Path | None = None) -> list[Path]:
    """Write NAME_ref.csv (the scenario's own semantics), with connections the references
    of the other semantics (NAME_<tag>_ref.csv), NAME_ref.opt, (with a schedule)
    NAME_in.csv and (for a scenario from a file) NAME_ref.digest beside the scenario or into
    `folder`; return the paths written or removed."""
    files = Files.beside(scenario.path, folder)
    kinds = crosscheck.signal_kinds(scenario.path)
    own = crosscheck.semantics_of(scenario.algorithm, scenario.initial_exchange)
    written = []
    for semantics in crosscheck.SEMANTICS:
        path = files.ref_for(semantics, own)
        if semantics == own or scenario.connections:
            coupled = replace(scenario, algorithm=semantics.algorithm, initial_exchange=semantics.initial_exchange)
            written.append(crosscheck.write_table(decimate(reference_table(coupled), kinds), path, kinds))
        elif path.exists():  # connections removed from the scenario
            path.unlink()
            written.append(path)
    options = Options(scenario.start, scenario.stop, scenario.step, crosscheck.REL_TOL, crosscheck.ABS_TOL,
                      crosscheck.RANGE_TOL, crosscheck.TIME_TOL)
    written.append(crosscheck.write_options(options, files.opt))
    if Path(scenario.path).is_file():
        written.append(crosscheck.write_made_from(scenario.path, files.digest))
    inputs = input_table(scenario)
    if inputs is not None:
        if len(scenario.instances) == 1:  # the file a tool feeds to the one FMU: its variables' names
            inputs = Table(tuple(n.partition(".")[2] for n in inputs.names), inputs.time, inputs.values, inputs.source)
            kinds_in = {n.partition(".")[2]: k for n, k in input_kinds(scenario).items()}
        else:
            kinds_in = input_kinds(scenario)
        written.append(crosscheck.write_table(inputs, files.inputs, kinds_in))
    elif files.inputs.exists():
        files.inputs.unlink()  # a schedule removed from the scenario
        written.append(files.inputs)
    return written
