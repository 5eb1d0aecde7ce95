"""Per-FMU Cross-Check sets (docs/conformance.md): each FMU alone, as the FMI Cross-Check
has them, so a tool can be checked on one FMU with no coupling ambiguity.

`scenarios/fmus/<CASE>/<Model>.toml` is a scenario with one instance, derived from a
coupled scenario by the independent path: the instance's start values and scheduled
inputs as there, and for the leg model the flexor/extensor commands it receives there
(reference.leg_commands, the scenario's own master) as a schedule. Beside it,
`obbcpg refs` writes `<Model>_in.csv` (bare variable names: the file a tool feeds to
the FMU), `<Model>_ref.csv` and `<Model>_ref.opt`. The SignalTable has no inputs: its
set plays the table of its own fmu.toml over TABLE_EXPERIMENT.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..cosim.locate import entry_text
from ..cosim.scenario import load_scenario
from ..cosim.system import Scenario
from .reference import leg_commands, write_references

#: Case folder -> (the coupled scenario it comes from, the instance taken alone); None: the
#: FMU of that name alone, playing what its fmu.toml holds (the SignalTable's table).
CASES = {
    "ObbCpg": ("paper_fig3", "obb"),
    "HexapodCpg": ("hexapod_transitions", "cpg"),
    "QuadrupedCpg": ("quadruped_walk_trot", "cpg"),
    "LegDynamics_wave": ("hexapod_wave", "legs"),
    "LegDynamics_transitions": ("hexapod_transitions", "legs"),
    "SignalTable": (None, "table"),
}
#: The SignalTable set's start, stop and step (s): a step of 0.25 s puts the table's change at
#: 1.3 s between two communication points, its others on one.
TABLE_EXPERIMENT = (0.0, 4.0, 0.25)


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _inline(values: dict) -> str:
    return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in values.items()) + " }"


def set_text(source: Scenario, name: str, folder: Path) -> str:
    """The scenario file of instance `name` of `source` alone, to be written into `folder`."""
    inst = source.instances[name]
    parameters = {v.name: value for v, value in inst.parameters}
    changes: dict[float, dict] = {}
    labels = {}
    in_force = {v.name: inst.start_value(v) for v in inst.inputs()}
    for change in source.schedule:  # the inputs it changes (a reversibility asked for sets s_X again)
        mine = {v.name: value for v, value in change.values if v.instance == name and value != in_force[v.name]}
        in_force.update(mine)
        if mine:
            changes.setdefault(change.time, {}).update(mine)
            labels[change.time] = change.label
    if any(c.target.instance == name for c in source.connections):
        steps = leg_commands(source, name)
        parameters.update(steps[0])  # the commands of the first step, as start values
        for n in range(1, len(steps)):
            moved = {k: v for k, v in steps[n].items() if v != steps[n - 1][k]}
            if moved:
                changes.setdefault(source.time(n), {}).update(moved)
    fmu = entry_text(inst.fmu, inst.model_name, folder)
    lines = [f"# {inst.model_name} alone, from scenarios/{source.name}.toml (written by `obbcpg refs --fmu-sets`).",
             f"description = {_toml(f'{inst.model_name} alone: instance {name} of {source.name}')}", "",
             "[experiment]", f"start = {source.start!r}", f"stop = {source.stop!r}", f"step = {source.step!r}", "",
             f"[instances.{name}]", f"fmu = {_toml(fmu)}"]
    if parameters:
        lines.append(f"parameters = {_inline(parameters)}")
    for t in sorted(changes):
        lines += ["", "[[schedule]]", f"time = {t!r}"]
        if labels.get(t):
            lines.append(f"label = {_toml(labels[t])}")
        lines.append(f"set = {_inline({f'{name}.{k}': v for k, v in changes[t].items()})}")
    lines += ["", "[record]", f'variables = ["{name}.*"]', ""]
    return "\n".join(lines)


def table_set_text(model_name: str, name: str) -> str:
    """The scenario file of FMU `model_name` (named by model) alone as instance `name`, over TABLE_EXPERIMENT."""
    start, stop, step = TABLE_EXPERIMENT
    return "\n".join([f"# {model_name} alone, playing its own table (written by `obbcpg refs --fmu-sets`).",
                      f"description = {_toml(f'{model_name} alone: the table of fmu_src/{model_name}/fmu.toml')}",
                      "", "[experiment]", f"start = {start!r}", f"stop = {stop!r}", f"step = {step!r}", "",
                      f"[instances.{name}]", f"fmu = {_toml(model_name)}", "", "[record]", f'variables = ["{name}.*"]', ""])


def write_fmu_sets(scenarios: Path, dest: Path | None = None, build_missing: bool = False) -> list[Path]:
    """Write every case of CASES from the scenarios in `scenarios` into `dest` (default
    `scenarios`/fmus), with its reference files; the paths written. `build_missing`: as load_scenario's."""
    dest = dest or scenarios / "fmus"
    written = []
    for case, (source_name, name) in CASES.items():
        folder = dest / case
        folder.mkdir(parents=True, exist_ok=True)
        if source_name is None:
            path = folder / f"{case}.toml"
            path.write_text(table_set_text(case, name))
        else:
            source = load_scenario(scenarios / f"{source_name}.toml", build_missing=build_missing)
            path = folder / f"{source.instances[name].model_name}.toml"
            path.write_text(set_text(source, name, folder))
        written.append(path)
        written += write_references(load_scenario(path, build_missing=build_missing))
    return written
