"""Reference traces of a scenario by the independent path, and `obbcpg refs` (docs/conformance.md).

No FMU, no fmpy, no co-simulation master: the CPGs are the exact rational core
(`simulate(..., exact=True)`: an OBB, paper Sections II.B and III.A-B; a network CPG such
as HexapodCpg or QuadrupedCpg, Section III.C, from its network file and presets), a body is
the core.body.Body its kind names (`core.legs.LegModel`, `core.mujoco_body.MujocoBody`: the
same maths and MuJoCo calls, no FMI) built as its FMU builds it and stepped by hand. Which
model an instance holds, its signals and its data files come from the FMU's declaration (fmu_src/<Name>/fmu.toml); only the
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
from ..core.network import load
from ..core.params import EdgeParams
from ..core.simulate import simulate
from ..core.timing import last_update_within
from ..core.topology import OBB
from ..cosim.coupling import coupling_of
from ..cosim.schedule import InputSchedule
from ..cosim.system import Instance, Scenario
from ..fmi.catalog import declaration_of
from ..fmi.declarations import FmuDeclaration
from ..fmi.kinds import BODY, CPG, SOURCE, resolve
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
    """The commands a body gets for each communication step (its declaration's `commands`), as
    the master passes them (module docstring): connected ones from the CPG, the others as scheduled."""
    connected = {c.target.name: c.source for c in scenario.connections if c.target.instance == inst.name}
    starts = {v.name: inst.start_value(v) for v in inst.inputs()}
    schedule = InputSchedule(scenario)
    coupling = coupling_of(scenario.algorithm, scenario.initial_exchange)
    names = declaration_of(inst.model_name).commands
    out = []
    for n in range(scenario.steps):
        held = schedule.inputs_of(inst.name, n)
        point = coupling.source_point(n)
        commands = {}
        for name in names:
            source = connected.get(name)
            if source is None:
                commands[name] = float(held[name])
            elif point is not None:
                K, values = cpgs[source.instance]
                commands[name] = float(values[source.name][K[point]])
            else:
                commands[name] = float(starts[name])  # no exchange before this step: the start value
        out.append(commands)
    return out


def _body_outputs(scenario: Scenario, inst: Instance, declaration: FmuDeclaration,
                  cpgs: dict) -> list[dict[str, float]]:
    """A body (core.body.Body, the class its kind names, made as its FMU makes it): its outputs
    at every communication point, stepped by hand with the commands the master would pass."""
    parameters = {v.name: inst.start_value(v) for v in declaration.variables if v.causality == "parameter"}
    model = declaration.kind_entry.body_class().build(parameters, declaration.files(lambda name: DATA / name),
                                                      scenario.start)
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


#: Reference generator (fmi.kinds Kind.reference) -> how the independent path computes that kind
#: of model. By the kind's role: a CPG's (K per point, outputs per update) from (scenario,
#: instance, declaration); a body's outputs per point from those and the CPGs' outputs; a
#: signal source's outputs per point from (scenario, instance, declaration).
GENERATORS = {"obb": _obb_outputs, "network_cpg": _network_outputs, "body": _body_outputs,
              "signal_table": _table_outputs}


def generator(declaration: FmuDeclaration):
    """The reference generator of the declaration's kind; ValueError naming the kind without one."""
    kind = declaration.kind_entry
    return resolve(kind, kind.reference, GENERATORS, "conformance.reference.GENERATORS")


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
        if source.kind_entry.role != CPG or target.kind_entry.role != BODY:
            raise ValueError(f"{scenario.path}: {c.entry}: the reference path couples CPG outputs to leg-model "
                             f"inputs only ({c.source.path} is {source.model_name}, {c.target.path} is "
                             f"{target.model_name})")
    return found


def _cpg_outputs(scenario: Scenario, declarations: dict[str, FmuDeclaration]) -> dict:
    """Instance -> (K per point, outputs per update) of every CPG instance."""
    return {name: generator(declarations[name])(scenario, inst, declarations[name])
            for name, inst in scenario.instances.items() if declarations[name].kind_entry.role == CPG}


def leg_commands(scenario: Scenario, legs: str) -> list[dict[str, float]]:
    """The commands (flexor_*, extensor_*) leg instance `legs` gets in each communication step
    of the scenario, by the independent path and the scenario's master semantics."""
    declarations = _declarations(scenario)
    return _leg_commands(scenario, scenario.instances[legs], _cpg_outputs(scenario, declarations))


def reference_table(scenario: Scenario) -> Table:
    """Every reference signal the scenario records, at every recorded point (start included)."""
    declarations = _declarations(scenario)
    cpgs = _cpg_outputs(scenario, declarations)
    legs = {name: generator(declarations[name])(scenario, inst, declarations[name], cpgs)
            for name, inst in scenario.instances.items() if declarations[name].kind_entry.role == BODY}
    legs.update({name: generator(declarations[name])(scenario, inst, declarations[name])  # outputs per point too
                 for name, inst in scenario.instances.items() if declarations[name].kind_entry.role == SOURCE})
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
