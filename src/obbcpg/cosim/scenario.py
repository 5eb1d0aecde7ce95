"""Co-simulation scenarios: the TOML file format and its validation (docs/scenarios.md).

A scenario names FMU instances, their start values, the connections between them, a
schedule of input changes over time (the paper's transition commands, eq. 3), the
experiment (start, stop, communication step, master algorithm) and what to record.
`load_scenario` reads and checks all of it against the FMUs' modelDescription.xml
before any FMU is instantiated; every problem is a ValueError of one line naming the
file, the entry and the value. Inputs that nothing drives give a warning.

Times are in seconds. Communication point n is at t = start + n * step, computed that
way (no accumulated sum), and schedule times must be communication points.
"""

from __future__ import annotations

import difflib
import math
import re
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..core.files import read_toml as read_toml_file
from .coupling import ALGORITHMS
from .fmu_ref import resolve_fmu
from .system import Change, Connection, Instance, Scenario, Variable

#: FMI 2.0 value types a connection or a schedule entry can carry.
CONNECTABLE = ("Real", "Integer", "Boolean")
#: Relative tolerance on "this time is a whole number of communication steps".
GRID_TOLERANCE = 1e-9

#: The FMI 2 Integer range (fmi2Integer is a 32-bit int).
INTEGER_RANGE = (-2**31, 2**31 - 1)

#: Bounds of a run, checked before any FMU is loaded: communication steps, and the bytes
#: the record takes (one double per recorded column and row, times and store copies included).
MAX_STEPS = 10**9
MAX_RECORD_BYTES = 2 * 2**30

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_FILE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")
_TOP_KEYS = {"description", "connections", "experiment", "instances", "schedule", "record", "fmus"}
#: Which flavour of the FMUs a scenario runs (`fmus = ...` in the file, `--fmus` on the command line;
#: where each is found: cosim.fmu_ref).
FLAVOURS = ("python", "native", "native-fmi2", "native-fmi3")
_EXPERIMENT_KEYS = {"start", "stop", "step", "algorithm", "initial_exchange"}
_INSTANCE_KEYS = {"fmu", "parameters"}
_SCHEDULE_KEYS = {"time", "set", "label"}
_RECORD_KEYS = {"variables", "interval"}


# -- reading ---------------------------------------------------------------------------
class _Reader:
    """Reads one scenario (a file, or a dict made in Python: `path` is then where its file
    would be); every error names the file (or the dict) and the entry."""

    def __init__(self, path: Path, label: str | None = None):
        self.path = path
        self.label = str(path) if label is None else label

    def fail(self, message: str) -> ValueError:
        return ValueError(f"{self.label}: {message}")

    def check_keys(self, table: dict, allowed: set[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                hint = _suggest(key, allowed)
                toml_hint = ("; top-level keys such as connections and description must come before the "
                             "first [table] in TOML") if key in _TOP_KEYS and where else ""
                raise self.fail(f"{where + '.' if where else ''}{key}: unknown entry{hint}{toml_hint}")


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(sorted(choices))})"


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _on_grid(offset: float, step: float) -> int | None:
    """offset / step when it is a whole number within the grid tolerance, else None."""
    n = round(offset / step)
    return n if abs(n * step - offset) <= GRID_TOLERANCE * max(abs(offset), step) else None


def _typed_start(variable_type: str, text: str | None) -> Any:
    if text is None:
        return None
    if variable_type == "Real":
        return float(text)
    if variable_type in ("Integer", "Enumeration"):
        return int(text)
    if variable_type == "Boolean":
        return text in ("true", "1")
    return text


def coerce(variable: Variable, value: Any, where: str) -> Any:
    """A TOML value as the variable's FMI type, or ValueError naming `where` and the value."""
    kind = variable.type
    if kind == "Real":
        if not _number(value) or not math.isfinite(value):
            raise ValueError(f"{where} = {value!r}: {variable.path} is Real, give a finite number")
        return float(value)
    if kind in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} = {value!r}: {variable.path} is {kind}, give a whole number")
        low, high = INTEGER_RANGE
        if not low <= value <= high:
            raise ValueError(f"{where} = {value!r}: {variable.path} is {kind}, outside the FMI 2 range "
                             f"{low}..{high}")
        return value
    if kind == "Boolean":
        if not isinstance(value, bool):
            raise ValueError(f"{where} = {value!r}: {variable.path} is Boolean, give true or false")
        return value
    if not isinstance(value, str):
        raise ValueError(f"{where} = {value!r}: {variable.path} is String, give a quoted text")
    return value


#: FMI 3 value types as the runner names them (FMI 2 names).
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer"}


def read_variables(instance: str, fmu: Path, reader: _Reader, where: str):
    """(guid or instantiationToken, modelIdentifier, modelName, {name: Variable}, FMI version 2 or 3)
    from an FMU's modelDescription.xml (FMI 3 types named as FMI 2's: Float64 Real, Int32 Integer)."""
    from fmpy import read_model_description

    try:
        md = read_model_description(str(fmu), validate=False)
    except Exception as error:  # fmpy raises bare Exceptions for a bad zip or XML
        raise reader.fail(f"{where} = {str(fmu)!r}: not a readable FMU ({error})") from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise reader.fail(f"{where} = {str(fmu)!r}: FMI version {md.fmiVersion}, the runner needs FMI 2.0 or 3.0")
    if md.coSimulation is None:
        raise reader.fail(f"{where} = {str(fmu)!r}: not a co-simulation FMU")
    variables = {}
    for v in md.modelVariables:
        if v.causality == "independent":  # FMI 3 time
            continue
        kind = _FMI3_TYPES.get(v.type, v.type)
        variables[v.name] = Variable(instance, v.name, kind, v.causality, v.variability,
                                     v.valueReference, _typed_start(kind, v.start))
    token = md.guid if md.fmiVersion == "2.0" else md.instantiationToken
    return token, md.coSimulation.modelIdentifier, md.modelName, variables, int(md.fmiVersion[0])


def read_toml(path: Path, kind: str, top_keys: set[str]) -> tuple[_Reader, dict, str]:
    """(reader, table, description) of a TOML file of `kind` (scenario, sweep) whose top-level
    keys must be among `top_keys`; ValueError of one line for a file that `core.files.read_toml`
    refuses."""
    reader = _Reader(path)
    data = read_toml_file(path, kind)
    return reader, data, _description(reader, data, top_keys)


def _description(reader: _Reader, data: dict, top_keys: set[str]) -> str:
    """The description of a file's top-level table, whose keys must be among `top_keys`."""
    reader.check_keys(data, top_keys, "")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise reader.fail(f"description = {description!r}: must be a text")
    return description


def read_scenario_file(path: Path) -> tuple[_Reader, dict, str]:
    """`read_toml` of a scenario file."""
    return read_toml(path, "scenario", _TOP_KEYS)


def load_scenario(source: str | Path | dict, fmus: str | None = None, *, base: str | Path | None = None,
                  name: str = "scenario") -> Scenario:
    """Read and check a scenario (format: docs/scenarios.md). No FMU is instantiated.

    `source` is a scenario file, or a dict of the same tables and values as the file
    (`{"experiment": {"stop": 20.0, "step": 0.01}, "instances": {...}, ...}`). A file's
    relative FMU paths are relative to its folder; a dict's to `base` (default: the current
    directory). A dict's scenario is called `name` (its results folder, its messages);
    its `path` is `base/<name>.toml`, where its reference traces would be.

    `fmus` (python, native, native-fmi2, native-fmi3) overrides the scenario's `fmus`
    (default python): which flavour of its FMUs to run (FLAVOURS).

    Raises ValueError (one line: file or dict, entry, value) on any problem; warns
    (UserWarning) about inputs that nothing drives.
    """
    if isinstance(source, dict):
        if not isinstance(name, str) or not _FILE_NAME.match(name):
            raise ValueError(f"name = {name!r}: a scenario's name must be letters, digits, '_' or '-'")
        folder = Path.cwd() if base is None else Path(base)
        path = folder / f"{name}.toml"
        reader = _Reader(path, f"scenario {name!r} (a dict)")
        data, description = source, _description(reader, source, _TOP_KEYS)
    elif isinstance(source, (str, Path)):
        if base is not None:
            raise ValueError(f"base = {str(base)!r}: a scenario file's FMU paths are relative to its own folder")
        path = Path(source)
        reader, data, description = read_scenario_file(path)
    else:
        raise ValueError(f"scenario = {source!r}: give a scenario file (a path) or a dict of its tables")
    start, stop, step, steps, algorithm, initial_exchange = _read_experiment(reader, data.get("experiment"))
    flavour = data.get("fmus", "python") if fmus is None else fmus
    if flavour not in FLAVOURS:
        raise reader.fail(f"fmus = {flavour!r}: must be one of {', '.join(FLAVOURS)}")
    instances = _read_instances(reader, data.get("instances"), flavour)
    connections = _read_connections(reader, data.get("connections", []), instances)
    schedule = _read_schedule(reader, data.get("schedule", []), instances, connections, start, stop, step)
    record, every = _read_record(reader, data.get("record", {}), instances, schedule, step, steps)
    _check_size(reader, steps, every, record)
    _warn_undriven(reader.label, instances, connections, schedule)
    order = _stepping_order(instances, connections)
    return Scenario(path, path.stem, description, instances, connections, schedule, start, stop, step, steps,
                    algorithm, initial_exchange, record, every, order, flavour)


def _read_experiment(reader: _Reader, table: Any):
    if not isinstance(table, dict):
        raise reader.fail("[experiment] is missing: give start, stop and step (s)")
    reader.check_keys(table, _EXPERIMENT_KEYS, "experiment")
    values = {}
    for key, default in (("start", 0.0), ("stop", None), ("step", None)):
        value = table.get(key, default)
        if value is None:
            raise reader.fail(f"experiment.{key} is missing (s)")
        if not _number(value) or not math.isfinite(value):
            raise reader.fail(f"experiment.{key} = {value!r}: must be a finite number of seconds")
        values[key] = float(value)
    start, stop, step = values["start"], values["stop"], values["step"]
    if step <= 0:
        raise reader.fail(f"experiment.step = {table['step']!r}: the communication step must be > 0 s")
    if stop <= start:
        raise reader.fail(f"experiment.stop = {table['stop']!r}: must be after experiment.start = {start!r} s")
    steps = _on_grid(stop - start, step)
    if steps is None:
        raise reader.fail(f"experiment.stop = {table['stop']!r}: stop - start = {stop - start!r} s is not a whole "
                          f"number of steps of {step!r} s")
    algorithm = table.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise reader.fail(f"experiment.algorithm = {algorithm!r}: must be one of {', '.join(ALGORITHMS)}")
    initial_exchange = table.get("initial_exchange", True)
    if not isinstance(initial_exchange, bool):
        raise reader.fail(f"experiment.initial_exchange = {initial_exchange!r}: must be true or false")
    return start, stop, step, steps, algorithm, initial_exchange


def _read_instances(reader: _Reader, table: Any, flavour: str = "python") -> dict[str, Instance]:
    if not isinstance(table, dict) or not table:
        raise reader.fail("[instances] is missing: give each FMU instance a table [instances.NAME] with fmu = PATH")
    out = {}
    for name, spec in table.items():
        where = f"instances.{name}"
        if not _NAME.match(name):
            raise reader.fail(f"{where}: instance names must be identifiers (letters, digits, _)")
        if not isinstance(spec, dict):
            raise reader.fail(f"{where} = {spec!r}: must be a table with fmu = PATH")
        reader.check_keys(spec, _INSTANCE_KEYS, where)
        fmu_text = spec.get("fmu")
        if not isinstance(fmu_text, str) or not fmu_text:
            raise reader.fail(f"{where}.fmu = {fmu_text!r}: give a model name (e.g. \"HexapodCpg\") or the FMU "
                              f"file (relative to the scenario's folder)")
        try:
            fmu = resolve_fmu(fmu_text, reader.path, flavour, f"{where}.fmu")
        except ValueError as error:
            raise reader.fail(str(error)) from None
        guid, identifier, model_name, variables, fmi_version = read_variables(name, fmu, reader, f"{where}.fmu")
        parameters = spec.get("parameters", {})
        if not isinstance(parameters, dict):
            raise reader.fail(f"{where}.parameters = {parameters!r}: must be a table of variable = value")
        starts = []
        for key, value in parameters.items():
            entry = f"{where}.parameters.{key}"
            if key not in variables:
                raise reader.fail(f"{entry}: {model_name} has no variable {key!r}{_suggest(key, variables)}")
            v = variables[key]
            if v.causality not in ("parameter", "input") or v.variability == "constant":
                raise reader.fail(f"{entry}: {name}.{key} is {v.causality if v.variability != 'constant' else 'a constant'}; "
                                  f"only parameters and inputs take start values")
            try:
                starts.append((v, coerce(v, value, entry)))
            except ValueError as error:
                raise reader.fail(str(error)) from None
        out[name] = Instance(name, fmu, guid, identifier, model_name, variables, tuple(starts), fmi_version)
    return out


def _split(reader: _Reader, side: str, instances: dict[str, Instance], where: str) -> tuple[Instance, str]:
    instance, dot, name = side.strip().partition(".")
    if not dot or not name:
        raise reader.fail(f"{where}: {side.strip()!r} must be written instance.variable")
    if instance not in instances:
        raise reader.fail(f"{where}: unknown instance {instance!r}{_suggest(instance, instances)}")
    return instances[instance], name


def _pattern(name: str) -> re.Pattern | None:
    if name.count("*") > 1:
        return None
    return re.compile("^" + re.escape(name).replace(r"\*", "(.*)") + "$")


def _read_connections(reader: _Reader, entries: Any, instances: dict[str, Instance]) -> tuple[Connection, ...]:
    if not isinstance(entries, list):
        raise reader.fail(f"connections = {entries!r}: must be a list of 'a.x -> b.y' texts")
    out: list[Connection] = []
    driven: dict[str, str] = {}
    for i, text in enumerate(entries):
        where = f"connections[{i}] {text!r}"
        if not isinstance(text, str) or text.count("->") != 1:
            raise reader.fail(f"{where}: write 'instance.output -> instance.input' (one arrow)")
        left, right = text.split("->")
        source_instance, source_name = _split(reader, left, instances, where)
        target_instance, target_name = _split(reader, right, instances, where)
        if source_name.count("*") != target_name.count("*") or source_name.count("*") > 1:
            raise reader.fail(f"{where}: use one '*' on both sides or none")
        pairs = []
        if "*" in source_name:
            pattern = _pattern(source_name)
            for v in source_instance.variables.values():
                match = pattern.match(v.name)
                if match and v.causality == "output":
                    pairs.append((v.name, target_name.replace("*", match.group(1))))
            if not pairs:
                raise reader.fail(f"{where}: no output of {source_instance.name} matches {source_name!r}")
        else:
            pairs.append((source_name, target_name))
        for s_name, t_name in pairs:
            for inst, name in ((source_instance, s_name), (target_instance, t_name)):
                if name not in inst.variables:
                    raise reader.fail(f"{where}: {inst.model_name} ({inst.name}) has no variable {name!r}"
                                      f"{_suggest(name, inst.variables)}")
            s, t = source_instance.variables[s_name], target_instance.variables[t_name]
            if s.causality != "output":
                raise reader.fail(f"{where}: {s.path} is {_causality(s)}; a connection starts at an output")
            if t.causality != "input":
                what = "two outputs" if t.causality == "output" else f"an output and {_causality(t)}"
                raise reader.fail(f"{where}: {t.path} is {_causality(t)}; a connection between {what} "
                                  f"(it must end at an input)")
            if s.type != t.type:
                raise reader.fail(f"{where}: mismatched types, {s.path} is {s.type} and {t.path} is {t.type}")
            if s.type not in CONNECTABLE:
                raise reader.fail(f"{where}: {s.path} is {s.type}; only {', '.join(CONNECTABLE)} can be connected")
            if s.instance == t.instance:
                raise reader.fail(f"{where}: {s.path} -> {t.path} connects an instance to itself")
            if t.path in driven:
                raise reader.fail(f"{where}: {t.path} is already driven by {driven[t.path]}")
            driven[t.path] = where
            out.append(Connection(s, t, where))
    return tuple(out)


def _causality(v: Variable) -> str:
    return {"parameter": "a parameter", "calculatedParameter": "a calculated parameter", "input": "an input",
            "output": "an output", "local": "a local variable", "independent": "the independent variable"
            }.get(v.causality, v.causality)


def _flatten(table: dict, prefix: str = "") -> list[tuple[str, Any]]:
    """{cpg: {s_flexor: true}} and {"cpg.s_flexor": true} both give [("cpg.s_flexor", True)]."""
    items = []
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            items.extend(_flatten(value, name))
        else:
            items.append((name, value))
    return items


def _read_schedule(reader, entries, instances, connections, start, stop, step) -> tuple[Change, ...]:
    if not isinstance(entries, list):
        raise reader.fail(f"schedule = {entries!r}: write each entry as a [[schedule]] table")
    connected = {c.target.path: c.entry for c in connections}
    changes: list[Change] = []
    seen: dict[tuple[int, str], str] = {}  #: (point, input) -> the entry that sets it
    for i, entry in enumerate(entries):
        where = f"schedule[{i}]"
        if not isinstance(entry, dict):
            raise reader.fail(f"{where} = {entry!r}: must be a table with time and set")
        reader.check_keys(entry, _SCHEDULE_KEYS, where)
        time = entry.get("time")
        if not _number(time) or not math.isfinite(time):
            raise reader.fail(f"{where}.time = {time!r}: must be a number of seconds")
        time = float(time)
        if not start < time < stop:
            raise reader.fail(f"{where}.time = {entry['time']!r}: outside the time span ({start!r} s, {stop!r} s) "
                              f"of [experiment]; a value at the start is a start value in [instances.NAME.parameters]")
        point = _on_grid(time - start, step)
        if point is None:
            raise reader.fail(f"{where}.time = {entry['time']!r}: not a communication point "
                              f"(start {start!r} s plus a whole number of steps of {step!r} s)")
        table = entry.get("set")
        if not isinstance(table, dict) or not table:
            raise reader.fail(f"{where}.set = {table!r}: give the inputs to change, e.g. set = {{ cpg.s_j = true }}")
        label = entry.get("label", "")
        if not isinstance(label, str):
            raise reader.fail(f"{where}.label = {label!r}: must be a text")
        values, targets = [], []
        for name, value in _flatten(table):
            item = f"{where}.set.{name}"
            instance, variable_name = _split(reader, name, instances, item)
            if variable_name not in instance.variables:
                raise reader.fail(f"{item}: {instance.model_name} ({instance.name}) has no variable {variable_name!r}"
                                  f"{_suggest(variable_name, instance.variables)}")
            v = instance.variables[variable_name]
            try:
                if transition_inputs(instance, v) is not None:  # a reversibility asked for: r_X = target
                    target = coerce(v, value, item)
                    if target < 1:
                        raise ValueError(f"{item} = {value!r}: a reversibility in force must be at least 1")
                    targets.append((v, target))
                    pairs = [(s, coerce(s, x, item)) for s, x in target_values(instance, v, target)]
                else:
                    _check_scheduled(v, value, item)
                    pairs = [(v, coerce(v, value, item))]
            except ValueError as error:
                raise reader.fail(str(error)) from None
            for variable, typed in pairs:
                if variable.path in connected:
                    raise reader.fail(f"{item} = {value!r}: {variable.path} is driven by {connected[variable.path]}")
                if (point, variable.path) in seen:
                    raise reader.fail(f"{item}: {variable.path} is set twice at t = {time!r} s (also by "
                                      f"{seen[point, variable.path]})")
                seen[point, variable.path] = item
                values.append((variable, typed))
        changes.append(Change(time, point, tuple(values), label, tuple(targets)))
    changes.sort(key=lambda c: c.point)
    _check_in_force(reader, changes, instances, connected, seen)
    return tuple(changes)


def _check_scheduled(v: Variable, value: Any, item: str) -> None:
    """ValueError unless `v` is an input a schedule can set."""
    if v.causality != "input":
        hint = "; set it once in [instances.NAME.parameters]" if v.causality == "parameter" else ""
        raise ValueError(f"{item} = {value!r}: {v.path} is {_causality(v)}; only inputs can change during a run{hint}")
    if v.type not in CONNECTABLE:
        raise ValueError(f"{item} = {value!r}: {v.path} is {v.type}; only {', '.join(CONNECTABLE)} inputs can be "
                         f"scheduled")


def transition_inputs(instance: Instance, variable: Variable) -> tuple[Variable, Variable] | None:
    """(s_X, dr_X) when `variable` is a reversibility parameter r_X that the instance's FMU
    changes by the paper's transition signal (eq. 3: r_X + s_X * dr_X is in force), a
    Boolean input s_X and an Integer input dr_X; else None."""
    if variable.causality != "parameter" or variable.type != "Integer" or not variable.name.startswith("r_"):
        return None
    group = variable.name.removeprefix("r_")
    s, dr = instance.variables.get(f"s_{group}"), instance.variables.get(f"dr_{group}")
    if s is None or dr is None or (s.causality, s.type, dr.causality, dr.type) != ("input", "Boolean", "input",
                                                                                   "Integer"):
        return None
    return s, dr


def target_values(instance: Instance, variable: Variable, target: int) -> tuple[tuple[Variable, Any], ...]:
    """The transition signal that puts reversibility `target` of r_X `variable` in force:
    s_X = true, dr_X = target - the start value of r_X."""
    s, dr = transition_inputs(instance, variable)
    start = instance.start_value(variable)
    if start is None:
        raise ValueError(f"{variable.path} = {target!r}: {variable.path} has no start value to change from; give "
                         f"it one in [instances.{instance.name}.parameters]")
    return (s, True), (dr, target - start)


def with_targets(scenario: Scenario) -> Scenario:
    """The scenario with the transition signal of each reversibility its schedule asks for
    worked out again from the instances' start values (after a sweep changed them)."""
    schedule = []
    for change in scenario.schedule:
        values = dict(change.values)
        for variable, target in change.targets:
            values.update(target_values(scenario.instances[variable.instance], variable, target))
        schedule.append(replace(change, values=tuple(values.items())))
    return replace(scenario, schedule=tuple(schedule))


def _check_in_force(reader: _Reader, changes: list[Change], instances: dict[str, Instance],
                    connected: dict[str, str], seen: dict[tuple[int, str], str]) -> None:
    """Refuse a scheduled dr_X != 0 that is never in force: its s_X is false from the change
    until dr_X changes again (or the run ends), so r_X + s_X * dr_X never uses it."""
    for instance in instances.values():
        for r in instance.variables.values():
            pair = transition_inputs(instance, r)
            if pair is None or pair[0].path in connected:
                continue
            s, dr = pair
            s_changes = [(c.point, x) for c in changes for v, x in c.values if v == s]
            dr_changes = [(c, x) for c in changes for v, x in c.values if v == dr]
            for k, (change, value) in enumerate(dr_changes):
                following = dr_changes[k + 1][0] if k + 1 < len(dr_changes) else None
                end = math.inf if following is None else following.point
                held = [x for p, x in s_changes if p <= change.point]
                in_force = held[-1] if held else instance.start_value(s)
                if value == 0 or in_force or any(x for p, x in s_changes if change.point < p < end):
                    continue
                until = "the end of the run" if following is None else f"t = {following.time!r} s"
                raise reader.fail(f"{seen[change.point, dr.path]} = {value!r}: never in force: {s.path} is false from "
                                  f"t = {change.time!r} s to {until} (in force: {r.name} + {s.name} * {dr.name}, "
                                  f"eq. 3); set {s.path} = true too, or ask for the reversibility: "
                                  f"{r.path} = {instance.start_value(r) + value}")


def _read_record(reader, table, instances, schedule, step, steps) -> tuple[tuple[Variable, ...], int]:
    if not isinstance(table, dict):
        raise reader.fail(f"record = {table!r}: must be a [record] table")
    reader.check_keys(table, _RECORD_KEYS, "record")
    scheduled = {v.path: v for change in schedule for v, _ in change.values}
    recordable = [v for inst in instances.values() for v in inst.variables.values()
                  if v.causality == "output" or v.path in scheduled]
    recordable = [v for v in recordable if v.type in CONNECTABLE]
    patterns = table.get("variables", ["*.*"])
    if not isinstance(patterns, list) or not patterns or not all(isinstance(p, str) for p in patterns):
        raise reader.fail(f"record.variables = {patterns!r}: must be a list of 'instance.variable' names or patterns")
    chosen: dict[str, Variable] = {}
    for i, text in enumerate(patterns):
        where = f"record.variables[{i}] {text!r}"
        instance, dot, name = text.partition(".")
        if not dot or not name or text.count("*") > 2:
            raise reader.fail(f"{where}: write instance.variable, '*' matching any part")
        if instance != "*" and instance not in instances:
            raise reader.fail(f"{where}: unknown instance {instance!r}{_suggest(instance, instances)}")
        if "*" not in text:
            v = instances[instance].variables.get(name)
            if v is None:
                raise reader.fail(f"{where}: {instances[instance].model_name} ({instance}) has no variable {name!r}"
                                  f"{_suggest(name, instances[instance].variables)}")
            if v not in recordable:
                raise reader.fail(f"{where}: {v.path} is {_causality(v)} that does not change during the run; "
                                  f"record outputs and scheduled inputs")
            chosen.setdefault(v.path, v)
            continue
        pattern = re.compile("^" + re.escape(text).replace(r"\*", ".*") + "$")
        matched = [v for v in recordable if pattern.match(v.path)]
        if not matched:
            raise reader.fail(f"{where}: matches no output or scheduled input")
        for v in matched:
            chosen.setdefault(v.path, v)
    interval = table.get("interval", step)
    if not _number(interval) or interval <= 0:
        raise reader.fail(f"record.interval = {interval!r}: must be a number of seconds > 0")
    every = _on_grid(float(interval), step)
    if every is None or every < 1 or steps % every:
        raise reader.fail(f"record.interval = {interval!r}: must be a whole number of communication steps "
                          f"({step!r} s) that divides the run ({steps} steps)")
    return tuple(chosen.values()), every


def _check_size(reader: _Reader, steps: int, every: int, record) -> None:
    """Refuse, before any FMU is loaded, a run that cannot finish or whose record does not fit."""
    if steps > MAX_STEPS:
        raise reader.fail(f"experiment: {steps} communication steps; at most {MAX_STEPS} (make the step longer "
                          f"or the run shorter)")
    rows = steps // every + 1
    need = 8 * rows * (2 * len(record) + 2)  # the values, the store copies, the times
    if need > MAX_RECORD_BYTES:
        raise reader.fail(f"record: {rows} rows of {len(record)} variables need {need / 2**30:.1f} GiB; at most "
                          f"{MAX_RECORD_BYTES / 2**30:g} GiB (record fewer variables or a longer record.interval)")


def _warn_undriven(label: str, instances, connections, schedule) -> None:
    driven = {c.target.path for c in connections} | {v.path for change in schedule for v, _ in change.values}
    for inst in instances.values():
        given = {v.path for v, _ in inst.parameters}
        for v in inst.inputs():
            if v.path not in driven and v.path not in given:
                warnings.warn(f"{label}: input {v.path} is not connected nor scheduled: it keeps its start value "
                              f"{v.start!r}", stacklevel=3)


def _stepping_order(instances: dict[str, Instance], connections) -> tuple[str, ...]:
    """Instances in the order of the connection graph: every instance after those driving it.

    Where the graph has a loop, the first instance of the loop in file order goes first
    (it gets the others' outputs of the previous communication point).
    """
    feeds = {name: set() for name in instances}
    for c in connections:
        feeds[c.target.instance].add(c.source.instance)
    order: list[str] = []
    remaining = list(instances)
    while remaining:
        ready = [n for n in remaining if feeds[n] <= set(order)]
        chosen = ready[0] if ready else remaining[0]
        order.append(chosen)
        remaining.remove(chosen)
    return tuple(order)
