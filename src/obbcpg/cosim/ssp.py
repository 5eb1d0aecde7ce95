"""`obbcpg export-ssp`: a scenario as an SSP 1.0 package, and running it with fmpy's SSP master.

The .ssp is a zip: `SystemStructure.ssd` at its root and each FMU once under `resources/`.
The .ssd (written with ElementTree) declares one component per instance with the
connectors the scenario uses (connected, scheduled and recorded variables), the
connections, the start values as an inline ParameterBinding, and the experiment's start
and stop time (DefaultExperiment; the step goes in an annotation, SSP 1.0 has no field).
A scenario's input schedule becomes one more component, `schedule`: a SignalTable FMU
(`fmi.signal_table`) built from the schedule, with an output `<instance>_<variable>`
per scheduled input, connected to it, in the flavour of the scenario's FMUs: a package of
native FMUs has a native SignalTable too (FMI 2 or 3 as they are), so it needs no Python
in the importing tool. So every connection runs between two components,
which fmpy's and libcosim's SSP readers both take (libcosim takes no system connectors).

`simulate_exported` runs the package with `fmpy.ssp.simulation.simulate_ssp`, which
ignores ParameterBindings: the start values go in as its `parameter_set`. What fmpy
0.3.32 does, and how it lines up with our Jacobi master, is in docs/scenarios.md ("SSP export").
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..core.files import replace_atomically
from ..fmi.signal_table import build_signal_table
from .schedule import InputSchedule
from .system import Scenario, Variable

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ANNOTATION = "org.obbcpg.experiment"
SCHEDULE = "schedule"  #: the component that plays the input schedule
FMU_TYPE = "application/x-fmu-sharedlibrary"
for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV)):
    ET.register_namespace(_prefix, _uri)
ET.register_namespace("obbcpg", "urn:obbcpg")


def table_output(v: Variable) -> str:
    """The name of the schedule component's output that carries a scheduled input."""
    return f"{v.instance}_{v.name}"


def _value_text(v: Variable, value) -> str:
    if v.type == "Boolean":
        return "true" if value else "false"
    if v.type == "Real":
        return repr(float(value))
    return str(value)


def _sub(parent: ET.Element, ns: str, tag: str, **attributes) -> ET.Element:
    return ET.SubElement(parent, f"{{{ns}}}{tag}", {k: v for k, v in attributes.items() if v is not None})


def _connector(parent: ET.Element, name: str, kind: str, type_: str) -> None:
    connector = _sub(parent, SSD, "Connector", name=name, kind=kind)
    _sub(connector, SSC, type_)


def ssd_element(scenario: Scenario, sources: dict[str, str]) -> ET.Element:
    """The SystemStructure.ssd of a scenario; `sources` maps component -> path inside the .ssp
    (the schedule component's too, when the scenario has a schedule)."""
    s = scenario
    schedule = InputSchedule(s)
    if schedule and SCHEDULE in s.instances:
        raise ValueError(f"{s.path}: instances.{SCHEDULE}: the SSP export names the schedule's component "
                         f"{SCHEDULE!r}; rename the instance")
    names = [table_output(v) for v in schedule.variables]
    if len(set(names)) != len(names):
        raise ValueError(f"{s.path}: two scheduled inputs map to one schedule output name ({', '.join(names)})")
    used: dict[str, set[str]] = {name: set() for name in s.instances}
    for c in s.connections:
        used[c.source.instance].add(c.source.name)
        used[c.target.instance].add(c.target.name)
    for v in list(schedule.variables) + list(s.record):
        used[v.instance].add(v.name)
    root = ET.Element(f"{{{SSD}}}SystemStructureDescription", version="1.0", name=s.name)
    system = _sub(root, SSD, "System", name=s.name, description=s.description or None)
    elements = _sub(system, SSD, "Elements")
    for name in s.order:
        inst = s.instances[name]
        component = _sub(elements, SSD, "Component", name=name, type=FMU_TYPE, source=sources[name])
        connectors = _sub(component, SSD, "Connectors")
        for v in inst.variables.values():  # modelDescription order
            if v.name in used[name]:
                _connector(connectors, v.name, v.causality, v.type)
        if inst.parameters:
            binding = _sub(_sub(component, SSD, "ParameterBindings"), SSD, "ParameterBinding")
            values = _sub(binding, SSD, "ParameterValues")
            parameters = _sub(_sub(values, SSV, "ParameterSet", version="1.0", name=f"{name}_start_values"),
                              SSV, "Parameters")
            for v, value in inst.parameters:
                _sub(_sub(parameters, SSV, "Parameter", name=v.name), SSV, v.type, value=_value_text(v, value))
    if schedule:
        component = _sub(elements, SSD, "Component", name=SCHEDULE, type=FMU_TYPE, source=sources[SCHEDULE])
        connectors = _sub(component, SSD, "Connectors")
        for v in schedule.variables:
            _connector(connectors, table_output(v), "output", v.type)
    if s.connections or schedule:
        connections = _sub(system, SSD, "Connections")
        for c in s.connections:
            _sub(connections, SSD, "Connection", startElement=c.source.instance, startConnector=c.source.name,
                 endElement=c.target.instance, endConnector=c.target.name)
        for v in schedule.variables:
            _sub(connections, SSD, "Connection", startElement=SCHEDULE, startConnector=table_output(v),
                 endElement=v.instance, endConnector=v.name)
    experiment = _sub(root, SSD, "DefaultExperiment", startTime=repr(s.start), stopTime=repr(s.stop))
    annotation = _sub(_sub(experiment, SSD, "Annotations"), SSC, "Annotation", type=ANNOTATION)
    ET.SubElement(annotation, "{urn:obbcpg}experiment", stepSize=repr(s.step), algorithm=s.algorithm)
    ET.indent(root)
    return root


def ssd_text(scenario: Scenario, sources: dict[str, str]) -> str:
    """The SystemStructure.ssd as text (UTF-8 XML with its declaration)."""
    return ET.tostring(ssd_element(scenario, sources), encoding="unicode", xml_declaration=True) + "\n"


def table_flavour(scenario: Scenario) -> str:
    """The flavour of the schedule's SignalTable (signal_table.FLAVOURS): the scenario's FMUs'."""
    if scenario.flavour == "python":
        return "python"
    return "native-fmi3" if scenario.flavour == "native-fmi3" else "native-fmi2"


def build_schedule_fmu(scenario: Scenario, dest: Path) -> Path:
    """The scenario's input schedule as a SignalTable FMU at `dest`, in the flavour of its
    FMUs: output `<instance>_<variable>` holds each value from the communication point it is set at;
    its default experiment is the scenario's start, stop and step."""
    schedule = InputSchedule(scenario)
    signals = [(table_output(v), v.type, f"{v.path} as the schedule of {scenario.name} sets it")
               for v in schedule.variables]
    try:
        return build_signal_table(signals, [t for t, _, _ in schedule.rows],
                                  [list(row) for _, _, row in schedule.rows], dest, table_flavour(scenario),
                                  (scenario.start, scenario.stop, scenario.step))
    except ValueError as error:
        raise ValueError(f"{scenario.path}: schedule: {error}") from None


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
    with tempfile.TemporaryDirectory(prefix="obbcpg_ssp_") as tmp:
        if InputSchedule(scenario):
            table = build_schedule_fmu(scenario, Path(tmp) / "SignalTable.fmu")
            entry = "resources/SignalTable.fmu"
            if entry in files.values():  # an instance of the catalog's SignalTable is in the scenario too
                entry = f"resources/{SCHEDULE}_SignalTable.fmu"
            files[table] = sources[SCHEDULE] = entry
        text = ssd_text(scenario, sources)
        with replace_atomically(path, "wb") as out, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("SystemStructure.ssd", text)
            for fmu, entry in files.items():
                zf.write(fmu, entry)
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


def simulate_exported(scenario: Scenario, ssp: str | Path):
    """Run an exported scenario with fmpy's `simulate_ssp` (fixed-step Jacobi without the
    initial exchange) over the scenario's span and step, with its start values, and return
    its structured result, one row per communication step: column `time` (the start of the
    step) and one column per declared connector, named `<component>.<connector>`, holding
    the values after that step. (fmpy's running-sum time adds a row past the stop: cut.)"""
    from fmpy.ssp.simulation import simulate_ssp

    rows = simulate_ssp(str(ssp), start_time=scenario.start, stop_time=scenario.stop, step_size=scenario.step,
                        parameter_set=fmpy_parameter_set(scenario))
    return rows[: scenario.steps]
