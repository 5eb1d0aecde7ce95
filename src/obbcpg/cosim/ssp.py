"""`obbcpg export-ssp`: a scenario as an SSP 1.0 package, and running it with fmpy's SSP master.

The .ssp is a zip: `SystemStructure.ssd` at its root, each FMU once under `resources/`,
and `resources/<scenario>_in.csv`, the schedule as a table of the system's inputs over
time (FMI Cross-Check style). The .ssd declares one component per instance with the
connectors the scenario uses (connected, scheduled and recorded variables), the
connections, the start values as an inline ParameterBinding, each scheduled input as a
system input connector `<instance>_<variable>` wired to it, and the experiment's start
and stop time (DefaultExperiment; the step goes in an annotation, SSP 1.0 has no field).

`simulate_exported` runs the package with `fmpy.ssp.simulation.simulate_ssp`, which
ignores ParameterBindings and the schedule file: start values go in as its
`parameter_set` and the schedule as its `input` functions. What fmpy 0.3.32 does, and
how it lines up with our Jacobi master, is in docs/scenarios.md ("SSP export").
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .scenario import Scenario, Variable

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ANNOTATION = "org.obbcpg.experiment"


def system_input(v: Variable) -> str:
    """The name of the system input connector that carries a scheduled input."""
    return f"{v.instance}_{v.name}"


def _value_text(v: Variable, value) -> str:
    if v.type == "Boolean":
        return "true" if value else "false"
    if v.type == "Real":
        return repr(float(value))
    return str(value)


def ssd_text(scenario: Scenario, sources: dict[str, str]) -> str:
    """The SystemStructure.ssd of a scenario; `sources` maps instance -> path inside the .ssp."""
    s = scenario
    scheduled = {v.path: v for change in s.schedule for v, _ in change.values}
    used: dict[str, set[str]] = {name: set() for name in s.instances}
    for c in s.connections:
        used[c.source.instance].add(c.source.name)
        used[c.target.instance].add(c.target.name)
    for v in list(scheduled.values()) + list(s.record):
        used[v.instance].add(v.name)
    names = [system_input(v) for v in scheduled.values()]
    if len(set(names)) != len(names):
        raise ValueError(f"{s.path}: two scheduled inputs map to one system connector name ({', '.join(names)})")
    q = quoteattr
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<ssd:SystemStructureDescription xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" xmlns:ssv="{SSV}" '
           f'version="1.0" name={q(s.name)}>',
           f'  <ssd:System name={q(s.name)} description={q(s.description)}>']
    if scheduled:
        out.append("    <ssd:Connectors>")
        for v in scheduled.values():
            out.append(f'      <ssd:Connector name={q(system_input(v))} kind="input"><ssc:{v.type}/></ssd:Connector>')
        out.append("    </ssd:Connectors>")
    out.append("    <ssd:Elements>")
    for name in s.order:
        inst = s.instances[name]
        out.append(f'      <ssd:Component name={q(name)} type="application/x-fmu-sharedlibrary" source={q(sources[name])}>')
        out.append("        <ssd:Connectors>")
        for v in inst.variables.values():  # modelDescription order
            if v.name in used[name]:
                out.append(f'          <ssd:Connector name={q(v.name)} kind="{v.causality}"><ssc:{v.type}/></ssd:Connector>')
        out.append("        </ssd:Connectors>")
        if inst.parameters:
            out += ["        <ssd:ParameterBindings>", "          <ssd:ParameterBinding>",
                    "            <ssd:ParameterValues>",
                    f'              <ssv:ParameterSet version="1.0" name={q(name + "_start_values")}>',
                    "                <ssv:Parameters>"]
            for v, value in inst.parameters:
                out.append(f'                  <ssv:Parameter name={q(v.name)}><ssv:{v.type} value={q(_value_text(v, value))}/>'
                           f'</ssv:Parameter>')
            out += ["                </ssv:Parameters>", "              </ssv:ParameterSet>",
                    "            </ssd:ParameterValues>", "          </ssd:ParameterBinding>",
                    "        </ssd:ParameterBindings>"]
        out.append("      </ssd:Component>")
    out.append("    </ssd:Elements>")
    if s.connections or scheduled:
        out.append("    <ssd:Connections>")
        for c in s.connections:
            out.append(f'      <ssd:Connection startElement={q(c.source.instance)} startConnector={q(c.source.name)} '
                       f'endElement={q(c.target.instance)} endConnector={q(c.target.name)}/>')
        for v in scheduled.values():
            out.append(f'      <ssd:Connection startConnector={q(system_input(v))} endElement={q(v.instance)} '
                       f'endConnector={q(v.name)}/>')
        out.append("    </ssd:Connections>")
    out.append("  </ssd:System>")
    out += [f'  <ssd:DefaultExperiment startTime="{s.start!r}" stopTime="{s.stop!r}">',
            "    <ssd:Annotations>",
            f'      <ssc:Annotation type="{ANNOTATION}"><experiment xmlns="urn:obbcpg" stepSize="{s.step!r}" '
            f'algorithm="{s.algorithm}"/></ssc:Annotation>',
            "    </ssd:Annotations>",
            "  </ssd:DefaultExperiment>",
            "</ssd:SystemStructureDescription>", ""]
    return "\n".join(out)


def schedule_csv(scenario: Scenario) -> str:
    """The schedule as a Cross-Check style input table: time, then each system input; a row at
    the start with the start values, then one per change (values in force from that time)."""
    s = scenario
    scheduled = list({v.path: v for change in s.schedule for v, _ in change.values}.values())
    current = {v.path: s.instances[v.instance].start_value(v) for v in scheduled}
    rows = [(s.start, dict(current))]
    for change in s.schedule:
        current.update({v.path: value for v, value in change.values})
        rows.append((change.time, dict(current)))
    lines = [",".join(["time"] + [system_input(v) for v in scheduled])]
    for t, values in rows:
        lines.append(",".join([f"{t:.12g}"] + [str(int(values[v.path])) if v.type != "Real" else repr(values[v.path])
                                               for v in scheduled]))
    return "\n".join(lines) + "\n"


def export_ssp(scenario: Scenario, path: str | Path) -> Path:
    """Write the scenario as an SSP 1.0 package and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sources, files = {}, {}
    for name in scenario.order:
        fmu = scenario.instances[name].fmu
        if fmu not in files:
            entry = f"resources/{fmu.name}"
            if entry in files.values():
                entry = f"resources/{name}_{fmu.name}"
            files[fmu] = entry
        sources[name] = files[fmu]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_text(scenario, sources))
        for fmu, entry in files.items():
            zf.write(fmu, entry)
        if scenario.schedule:
            zf.writestr(f"resources/{scenario.name}_in.csv", schedule_csv(scenario))
    return path


def fmpy_parameter_set(scenario: Scenario):
    """The scenario's start values as an fmpy ParameterSet for `simulate_ssp(parameter_set=...)`.

    Values are typed (fmpy's set_value turns any text, "false" included, into true), and
    String values equal to the FMU's own start are left out; others raise ValueError,
    since fmpy 0.3.32's SSP master cannot set String variables.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet

    out = ParameterSet(name=f"{scenario.name}_start_values")
    for inst in scenario.instances.values():
        for v, value in inst.parameters:
            if v.type == "String":
                if value == v.start:
                    continue
                raise ValueError(f"{scenario.path}: instances.{inst.name}.parameters.{v.name} = {value!r}: fmpy's "
                                 f"simulate_ssp cannot set String variables (its set_value knows Real, Integer, "
                                 f"Boolean); run this scenario with `obbcpg run`")
            out.parameters.append(Parameter(name=f"{inst.name}.{v.name}", type=v.type, value=value))
    return out


def fmpy_inputs(scenario: Scenario) -> dict:
    """`simulate_ssp(input=...)` functions of time for the scheduled inputs.

    fmpy evaluates a system input at the start of a step and passes it on only after the
    step (it is wired through a connection), so the value it reads at t is the one our
    master sets at t + step: each function returns the schedule's value at t + step.
    """
    s = scenario
    out = {}
    for v in {v.path: v for change in s.schedule for v, _ in change.values}.values():
        times = [s.start] + [c.time for c in s.schedule if any(x is v for x, _ in c.values)]
        values = [s.instances[v.instance].start_value(v)] + [val for c in s.schedule for x, val in c.values if x is v]
        out[system_input(v)] = _StepFunction(np.array(times), values, s.step)
    return out


class _StepFunction:
    """value(t) = the last value whose time is <= t + lead (within a relative 1e-9 of the step)."""

    def __init__(self, times: np.ndarray, values: list, lead: float):
        self.times, self.values, self.lead = times, values, lead

    def __call__(self, t: float):
        i = int(np.searchsorted(self.times, t + self.lead + 1e-9 * self.lead, side="right")) - 1
        return self.values[max(i, 0)]


def simulate_exported(scenario: Scenario, ssp: str | Path) -> np.ndarray:
    """Run an exported scenario with fmpy's `simulate_ssp` (fixed-step Jacobi) and return its
    structured result: column `time` (the start of each step) and one column per declared
    connector, named `<instance>.<variable>` (system inputs: their connector name), holding the values after that step."""
    from fmpy.ssp.simulation import simulate_ssp

    return simulate_ssp(str(ssp), start_time=scenario.start, stop_time=scenario.stop, step_size=scenario.step,
                        parameter_set=fmpy_parameter_set(scenario), input=fmpy_inputs(scenario))
