"""Co-simulation scenarios: the TOML file format and its validation (docs/scenarios.md).

A scenario names FMU instances, their start values, the connections between them, a
schedule of input changes over time (the paper's transition commands, eq. 3), the
experiment (start, stop, communication step, master algorithm) and what to record.
`load_scenario` reads and checks all of it against the FMUs' modelDescription.xml
before any FMU is instantiated; every problem is a ValueError of one line naming the
file, the entry and the value. Inputs that nothing drives give a warning. Where the
FMU files are is `locate`'s, what their modelDescription.xml says `model_description`'s, the
transition signal of a reversibility asked for (eq. 3) `core.transition`'s.

Times are in seconds. Communication point n is at t = start + n * step, computed that
way (no accumulated sum), and schedule times must be communication points.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path
from typing import Any

from ..core import transition
from ..core.files import TomlReader, read_toml, suggest
from ..fmi.declarations import limit_refusal
from . import memory
from .coupling import ALGORITHMS
from .locate import resolve_fmu
from .model_description import read_model_description
from .system import Change, Connection, Instance, Scenario, Variable, stepping_order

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
#: Most values of the schedule as a table, (changes + 1) x scheduled inputs: the table every
#: reader of it makes (schedule.InputSchedule: 8 MB of references), checked while reading.
MAX_SCHEDULE_VALUES = 10**6

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_FILE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_-]*$")
#: The top-level keys of a scenario file.
TOP_KEYS = {"description", "connections", "experiment", "instances", "schedule", "record", "fmus"}
#: Appended to an unknown key inside a table that is one of the top-level keys (`TomlReader.top_hint`).
TOP_HINT = "; top-level keys such as connections and description must come before the first [table] in TOML"
#: Which flavour of the FMUs a scenario runs (`fmus = ...` in the file, `--fmus` on the command line;
#: where each is found: cosim.locate).
FLAVOURS = ("python", "native", "native-fmi2", "native-fmi3")
_EXPERIMENT_KEYS = {"start", "stop", "step", "algorithm", "initial_exchange"}
_INSTANCE_KEYS = {"fmu", "parameters"}
_SCHEDULE_KEYS = {"time", "set", "label"}
_RECORD_KEYS = {"variables", "interval"}


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _on_grid(offset: float, step: float) -> int | None:
    """offset / step when it is a whole number within the grid tolerance, else None."""
    n = round(offset / step)
    return n if abs(n * step - offset) <= GRID_TOLERANCE * max(abs(offset), step) else None


def coerce(variable: Variable, value: Any, where: str, limits: bool = True) -> Any:
    """A TOML value as the variable's FMI type within its declared limits (min, max, a String's
    choices; not checked with `limits` false), or ValueError naming `where` and the value (and
    the limit)."""
    typed = _of_type(variable, value, where)
    refusal = limit_refusal(typed, variable.min, variable.max, variable.choices) if limits else None
    if refusal:
        raise ValueError(f"{where} = {value!r}: {variable.path} {refusal} (the FMU's declared "
                         f"{'choices' if variable.choices else 'limits'})")
    return typed


def _of_type(variable: Variable, value: Any, where: str) -> Any:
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


def scenario_reader(path: Path, label: str | None = None) -> TomlReader:
    """The reader of a scenario file at `path` (or of a dict, `label` naming it)."""
    return TomlReader(path, label, TOP_KEYS, TOP_HINT)


def read_scenario_file(path: Path) -> tuple[TomlReader, dict, str]:
    """(reader, table, description) of a scenario file; ValueError of one line for a file
    that `core.files.read_toml` refuses or whose top-level keys are unknown."""
    reader = scenario_reader(path)
    data = read_toml(path, "scenario")
    return reader, data, reader.description(data, TOP_KEYS)


def load_scenario(source: str | Path | dict, fmus: str | None = None, *, base: str | Path | None = None,
                  name: str = "scenario", build_missing: bool = False) -> Scenario:
    """Read and check a scenario (format: docs/scenarios.md). No FMU is instantiated.

    `source` is a scenario file, or a dict of the same tables and values as the file
    (`{"experiment": {"stop": 20.0, "step": 0.01}, "instances": {...}, ...}`). A file's
    relative FMU paths are relative to its folder; a dict's to `base` (default: the current
    directory). A dict's scenario is called `name` (its results folder, its messages);
    its `path` is `base/<name>.toml`, where its reference traces would be.

    `fmus` (python, native, native-fmi2, native-fmi3) overrides the scenario's `fmus`
    (default python): which flavour of its FMUs to run (FLAVOURS). An FMU named by model
    (`fmu = "HexapodCpg"`) that is not built yet is built into the build folder in force
    when `build_missing` is true (the CLI and `obbcpg.run` ask), else an error (cosim.locate).

    Raises ValueError (one line: file or dict, entry, value) on any problem; warns
    (UserWarning) about inputs that nothing drives.
    """
    if isinstance(source, dict):
        if not isinstance(name, str) or not _FILE_NAME.match(name):
            raise ValueError(f"name = {name!r}: a scenario's name must be letters, digits, '_' or '-'")
        folder = Path.cwd() if base is None else Path(base)
        path = folder / f"{name}.toml"
        reader = scenario_reader(path, f"scenario {name!r} (a dict)")
        data, description = source, reader.description(source, TOP_KEYS)
    elif isinstance(source, (str, Path)):
        if base is not None:
            raise ValueError(f"base = {str(base)!r}: a scenario file's FMU paths are relative to its own folder")
        path = Path(source)
        if not path.stem.strip("."):
            raise ValueError(f"{path}: a scenario's name (its file name without .toml) must have a character other "
                             f"than '.' (its results would be written to results/{path.stem})")
        reader, data, description = read_scenario_file(path)
    else:
        raise ValueError(f"scenario = {source!r}: give a scenario file (a path) or a dict of its tables")
    start, stop, step, steps, algorithm, initial_exchange = _read_experiment(reader, data.get("experiment"))
    flavour = data.get("fmus", "python") if fmus is None else fmus
    if flavour not in FLAVOURS:
        raise reader.fail(f"fmus = {flavour!r}: must be one of {', '.join(FLAVOURS)}")
    instances = _read_instances(reader, data.get("instances"), flavour, build_missing)
    connections = _read_connections(reader, data.get("connections", []), instances)
    schedule = _read_schedule(reader, data.get("schedule", []), instances, connections, start, stop, step)
    record, every = _read_record(reader, data.get("record", {}), instances, schedule, step, steps)
    _check_size(reader, steps, every, record)
    _warn_undriven(reader.label, instances, connections, schedule)
    order = stepping_order(instances, connections)
    return Scenario(path, path.stem, description, instances, connections, schedule, start, stop, step, steps,
                    algorithm, initial_exchange, record, every, order, flavour)


def _read_experiment(reader: TomlReader, table: Any):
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


def _read_instances(reader: TomlReader, table: Any, flavour: str, build_missing: bool) -> dict[str, Instance]:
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
            fmu = resolve_fmu(fmu_text, reader.path, flavour, f"{where}.fmu", build_missing)
            md = read_model_description(name, fmu, f"{where}.fmu")
        except ValueError as error:
            raise reader.fail(str(error)) from None
        except OSError as error:  # a path the system refuses (too long, ...): bad input, named by its entry
            raise reader.fail(f"{where}.fmu: cannot use the path ({len(fmu_text)} characters): "
                              f"{error.strerror or error}") from None
        model_name, variables = md.model_name, md.variables
        parameters = spec.get("parameters", {})
        if not isinstance(parameters, dict):
            raise reader.fail(f"{where}.parameters = {parameters!r}: must be a table of variable = value")
        starts = []
        for key, value in parameters.items():
            entry = f"{where}.parameters.{key}"
            if key not in variables:
                raise reader.fail(f"{entry}: {model_name} has no variable {key!r}{suggest(key, variables)}")
            v = variables[key]
            if v.causality not in ("parameter", "input") or v.variability == "constant":
                raise reader.fail(f"{entry}: {name}.{key} is {v.causality if v.variability != 'constant' else 'a constant'}; "
                                  f"only parameters and inputs take start values")
            try:
                starts.append((v, coerce(v, value, entry)))
            except ValueError as error:
                raise reader.fail(str(error)) from None
        out[name] = Instance(name, fmu, md.token, md.model_identifier, model_name, variables, tuple(starts),
                             md.fmi_version)
    return out


def _split(reader: TomlReader, side: str, instances: dict[str, Instance], where: str) -> tuple[Instance, str]:
    instance, dot, name = side.strip().partition(".")
    if not dot or not name:
        raise reader.fail(f"{where}: {side.strip()!r} must be written instance.variable")
    if instance not in instances:
        raise reader.fail(f"{where}: unknown instance {instance!r}{suggest(instance, instances)}")
    return instances[instance], name


def _pattern(name: str) -> re.Pattern | None:
    if name.count("*") > 1:
        return None
    return re.compile("^" + re.escape(name).replace(r"\*", "(.*)") + "$")


def _read_connections(reader: TomlReader, entries: Any, instances: dict[str, Instance]) -> tuple[Connection, ...]:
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
                                      f"{suggest(name, inst.variables)}")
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
    scheduled: set[str] = set()  #: the inputs set so far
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
        label = reader.text(entry.get("label", ""), f"{where}.label")
        values, targets = [], []
        for name, value in _flatten(table):
            item = f"{where}.set.{name}"
            instance, variable_name = _split(reader, name, instances, item)
            if variable_name not in instance.variables:
                raise reader.fail(f"{item}: {instance.model_name} ({instance.name}) has no variable {variable_name!r}"
                                  f"{suggest(variable_name, instance.variables)}")
            v = instance.variables[variable_name]
            try:
                asked = transition.requested(instance, v, value, item, coerce)  # a reversibility: r_X = target
                if asked is not None:
                    targets.append((v, asked[0]))
                    pairs = asked[1]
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
                scheduled.add(variable.path)
        if (len(entries) + 1) * len(scheduled) > MAX_SCHEDULE_VALUES:
            raise reader.fail(f"schedule: {len(entries)} changes of {len(scheduled)} inputs (by {where}) make a table of "
                              f"{(len(entries) + 1) * len(scheduled)} values; at most {MAX_SCHEDULE_VALUES} (fewer "
                              f"changes or fewer scheduled inputs)")
        changes.append(Change(time, point, tuple(values), label, tuple(targets)))
    changes.sort(key=lambda c: c.point)
    try:
        transition.check_in_force(changes, instances, connected, seen)
    except ValueError as error:
        raise reader.fail(str(error)) from None
    return tuple(changes)


def _check_scheduled(v: Variable, value: Any, item: str) -> None:
    """ValueError unless `v` is an input a schedule can set."""
    if v.causality != "input":
        hint = "; set it once in [instances.NAME.parameters]" if v.causality == "parameter" else ""
        raise ValueError(f"{item} = {value!r}: {v.path} is {_causality(v)}; only inputs can change during a run{hint}")
    if v.type not in CONNECTABLE:
        raise ValueError(f"{item} = {value!r}: {v.path} is {v.type}; only {', '.join(CONNECTABLE)} inputs can be "
                         f"scheduled")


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
            raise reader.fail(f"{where}: unknown instance {instance!r}{suggest(instance, instances)}")
        if "*" not in text:
            v = instances[instance].variables.get(name)
            if v is None:
                raise reader.fail(f"{where}: {instances[instance].model_name} ({instance}) has no variable {name!r}"
                                  f"{suggest(name, instances[instance].variables)}")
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


def _check_size(reader: TomlReader, steps: int, every: int, record) -> None:
    """Refuse, before any FMU is loaded, a run that cannot finish or whose record does not fit."""
    if steps > MAX_STEPS:
        raise reader.fail(f"experiment: {steps} communication steps; at most {MAX_STEPS} (make the step longer "
                          f"or the run shorter)")
    rows = steps // every + 1
    need = 8 * rows * (2 * len(record) + 2)  # the values, the store copies, the times
    if need > MAX_RECORD_BYTES:
        raise reader.fail(f"record: {rows} rows of {len(record)} variables need {need / 2**30:.1f} GiB; at most "
                          f"{MAX_RECORD_BYTES / 2**30:g} GiB (record fewer variables or a longer record.interval)")
    try:
        memory.check(need, f"record: {rows} rows of {len(record)} variables", "record fewer variables or a longer "
                     "record.interval")
    except ValueError as error:
        raise reader.fail(str(error)) from None


def _warn_undriven(label: str, instances, connections, schedule) -> None:
    driven = {c.target.path for c in connections} | {v.path for change in schedule for v, _ in change.values}
    for inst in instances.values():
        given = {v.path for v, _ in inst.parameters}
        for v in inst.inputs():
            if v.path not in driven and v.path not in given:
                warnings.warn(f"{label}: input {v.path} is not connected nor scheduled: it keeps its start value "
                              f"{v.start!r}", stacklevel=3)
