"""The variables of an FMU, declared once in `fmu_src/<Name>/fmu.toml` for every flavour.

The pythonfmu flavour registers them at instantiation; the native flavour's
modelDescription.xml and generated C header come from the same list. A manifest holds:

    model_name = "HexapodCpg"
    kind = "network_cpg"               # which model it is: a kind of fmi.kinds (its keys, legs, role)
    description = "..."
    network = "models/hexapod.toml"   # kind network_cpg: its network; its legs expand {leg}
    leg_parameters = "models/legs.toml" # kind legs: expands each = "leg_parameter"
    mjcf = "models/mujoco_hexapod.xml" # kind mujoco: the MuJoCo model (MJCF) it simulates
    data = ["models/hexapod.toml"]     # files the FMU carries under resources/data/
    variables_from = "../_shared/network_cpg.toml"  # optional: [[variables]] of a shared file

    [[variables]]
    name = "flexor_{leg}"              # "{leg}": one variable per leg of the network
    causality = "output"               # parameter | input | output
    type = "Real"                      # Real | Integer | Boolean | String
    start = 0.0
    unit = "1"                         # Real only; a unit of UNITS
    check = "discrete"                 # outputs: discrete | held | continuous | contact (CHECKS: the checker's rule)
    description = "flexor neuron of leg {leg}: 1.0 firing, 0.0 silent"

    [[variables]]
    name = "r_flexor"
    causality = "parameter"
    type = "Integer"
    start = "{first_r_flexor}"         # a word of the network: r of the first preset's group flexor
    min = 1                            # Real or Integer parameters and inputs: the least and greatest
                                       # value the model accepts (inclusive, as FMI's min and max;
                                       # "> 0" is min = 5e-324, the least positive double)

    [[variables]]
    name = "gait"
    type = "String"
    choices = ["{presets}"]            # a String's allowed values; "{presets}": each preset of the network

    [[variables]]
    each = "leg_parameter"             # one Real parameter per entry of leg_parameters

    [default_experiment]               # optional: the run a bare `fmpy simulate X.fmu` makes
    start = 0.0                        # s (default 0)
    stop = 20.0                        # s
    step = 0.1                         # s, the communication step

A signal table (`kind = "signal_table"`, e.g. a scenario's input schedule in an SSP
package) declares outputs only, of type Real, Integer or Boolean, and their values over
time in a `[table]`: `time` (s, non-decreasing, finite) and one column per output, each
with one entry per time (at most MAX_TABLE_ROWS):

    [table]
    time = [0.0, 20.0, 40.0]
    cpg_s_flexor = [false, true, true]

In names, descriptions and String starts, {leg} expands to each leg of the kind's legs (a
network's in its file's order, the leg model's six for a body), {network} to the network
file, {presets} to its presets, {first_preset} to the first and {first_r_<group>} (an Integer
start) to the first preset's r of that group. A String's `choices` end its description as
" (one of: a, b)" (CHOICES), which is how an importer reads them. Value references are the declaration order from 0. Variability follows from causality,
type and `check`: parameters are fixed, Real inputs continuous, other inputs discrete,
outputs discrete unless `check = "continuous"`.
"""

from __future__ import annotations

import math
import re
from functools import cached_property, lru_cache
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..core import legs as leg_model
from ..core.files import read_toml
from ..core.network import NetworkModel, load
from .kinds import FILE_KEYS, KEYS, LEG_MODEL, REGISTRY, Kind, kind_named

MANIFEST = "fmu.toml"
#: SI base-unit exponents of every unit an obbcpg FMU declares (UnitDefinitions).
UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg": {"kg": 1},
    "J": {"kg": 1, "m": 2, "s": -2},
}
TYPES = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
CAUSALITIES = ("parameter", "input", "output")
CHECKS = ("discrete", "held", "continuous", "contact")
#: Most rows a signal table may have (its times and values are compiled into the native FMU).
MAX_TABLE_ROWS = 100_000
#: The types a signal table's outputs may have; the range of an FMI Integer.
TABLE_TYPES = ("Real", "Integer", "Boolean")
INT32 = (-2**31, 2**31 - 1)
_KEYS = {"name", "causality", "type", "start", "unit", "check", "description", "each", "min", "max", "choices"}
#: How a String's choices end its description (both flavours; cosim.model_description reads it back).
CHOICES = " (one of: {})"
_CHOICES_AT_END = re.compile(r" \(one of: ([^()]*)\)$")
#: The least positive double: a min of "> 0" (FMI's min is inclusive).
ABOVE_ZERO = math.ulp(0.0)


@dataclass(frozen=True)
class Variable:
    """One FMU variable as every flavour declares it."""

    name: str
    type: str  #: Real, Integer, Boolean or String
    causality: str  #: parameter, input or output
    variability: str  #: fixed, discrete or continuous
    start: Any  #: start value (of the type's Python class)
    unit: str | None
    description: str
    vr: int  #: value reference: position in the declaration
    check: str | None = None  #: outputs: how the checker compares it (one of CHECKS)
    min: float | int | None = None  #: Real or Integer parameter or input: the least value accepted (inclusive)
    max: float | int | None = None  #: ... the greatest value accepted (inclusive)
    choices: tuple[str, ...] | None = None  #: String: the values accepted (also at the end of the description)

    def limit_attributes(self) -> dict[str, str]:
        """Its min and max as modelDescription attributes (a Real's as repr, exact)."""
        return {key: repr(float(value)) if self.type == "Real" else str(value)
                for key, value in (("min", self.min), ("max", self.max)) if value is not None}


@dataclass(frozen=True)
class FmuDeclaration:
    """An FMU's manifest with its variables expanded."""

    model_name: str
    kind: str  #: a kind of fmi.kinds.REGISTRY
    description: str
    folder: Path
    data: tuple[str, ...]  #: repository-relative files carried under resources/data/
    network: str | None  #: repository-relative network file of a CPG
    leg_parameters: str | None
    variables: tuple[Variable, ...]
    mjcf: str | None = None  #: repository-relative MJCF file of a MuJoCo body
    table: "SignalTableData | None" = None  #: kind signal_table: its times and values
    default_experiment: tuple[float, float, float] | None = None  #: (start, stop, step) in s
    legs: tuple[str, ...] | None = None  #: what {leg} expanded to (its kind's legs), None without legs
    shared_file: Path | None = None  #: the file its `variables_from` names, as found

    @property
    def kind_entry(self) -> Kind:
        """Its kind's entry in fmi.kinds.REGISTRY."""
        return REGISTRY[self.kind]

    @cached_property
    def commands(self) -> tuple[str, ...]:
        """A body's inputs from the CPG: each of its kind's commands for every leg (flexor_<leg>
        for each leg, then extensor_<leg>); () for the other kinds."""
        return tuple(command.format(leg=leg) for command in self.kind_entry.commands for leg in self.legs or ())

    def files(self, path_of: Callable[[str], Path]) -> dict[str, Path]:
        """Its data files by manifest key (fmi.kinds FILE_KEYS), each at `path_of(file name)`:
        what its body is built from (core.body.Body.build)."""
        return {key: path_of(getattr(self, key)) for key in FILE_KEYS if getattr(self, key, None)}

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def checks(self) -> dict[str, str]:
        """Output name -> checker rule."""
        return {v.name: v.check for v in self.variables if v.causality == "output"}

    @property
    def units(self) -> tuple[str, ...]:
        """The units its Reals use, sorted."""
        return tuple(sorted({v.unit for v in self.variables if v.unit}))


@dataclass(frozen=True)
class SignalTableData:
    """A signal table's rows: `rows[i]` (one value per variable, declaration order) holds
    from `times[i]` (s) until the next time."""

    times: tuple[float, ...]
    rows: tuple[tuple[Any, ...], ...]

    def row_at(self, t: float, step: float = 0.0) -> int:
        """The row in force at t (s): the last listed at a time <= t, within a relative 1e-9
        of max(|t|, step); the first row before the first time."""
        reach = t + 1e-9 * max(abs(t), step)
        low, high = 0, len(self.times)  # bisect: the first row listed after `reach`
        while low < high:
            middle = (low + high) // 2
            if self.times[middle] <= reach:
                low = middle + 1
            else:
                high = middle
        return max(low - 1, 0)


def _table_value(value: Any, kind: str, where: str) -> Any:
    """One entry of a table column, checked against its output's type."""
    if kind == "Boolean":
        if type(value) is not bool:
            raise _fail(where, f"{value!r} is not a Boolean (true or false)")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(where, f"{value!r} is not a number")
    if kind == "Integer":
        if type(value) is not int or not INT32[0] <= value <= INT32[1]:
            raise _fail(where, f"{value!r} is not an Integer in {INT32[0]}..{INT32[1]}")
        return value
    if not math.isfinite(value):
        raise _fail(where, f"{value!r} is not a finite Real")
    return float(value)


def _signal_table(table: Any, variables: tuple[Variable, ...], where: str) -> SignalTableData:
    """The [table] of a signal table, every entry checked (ValueError naming it)."""
    at = f"{where} table"
    if not isinstance(table, dict):
        raise _fail(where, "a signal table needs a [table] with time and one column per output")
    if not variables:
        raise _fail(where, "a signal table needs at least one output")
    for v in variables:
        if v.causality != "output" or v.type not in TABLE_TYPES:
            raise _fail(f"{where} {v.name}", f"a signal table has outputs of type {', '.join(TABLE_TYPES)} only "
                        f"(not a {v.causality} {v.type})")
        if v.name == "time":
            raise _fail(f"{where} {v.name}", "'time' is the table's time column (and FMI 3's independent variable)")
    names = ["time"] + [v.name for v in variables]
    unknown = [key for key in table if key not in names]
    if unknown:
        raise _fail(at, f"column {unknown[0]!r} is no output of the table")
    missing = [name for name in names if name not in table]
    if missing:
        raise _fail(at, f"no column {missing[0]!r}")
    times = table["time"]
    if not isinstance(times, list) or not 1 <= len(times) <= MAX_TABLE_ROWS:
        raise _fail(f"{at}.time", f"needs a list of 1 to {MAX_TABLE_ROWS} times")
    columns = []
    for v in variables:
        column = table[v.name]
        if not isinstance(column, list) or len(column) != len(times):
            length = len(column) if isinstance(column, list) else type(column).__name__
            raise _fail(f"{at}.{v.name}", f"has {length} entries; time has {len(times)}")
        columns.append([_table_value(x, v.type, f"{at}.{v.name}[{i}]") for i, x in enumerate(column)])
    checked = [_table_value(t, "Real", f"{at}.time[{i}]") for i, t in enumerate(times)]
    for i in range(1, len(checked)):
        if checked[i] < checked[i - 1]:
            raise _fail(f"{at}.time[{i}]", f"{checked[i]!r} s is before the time before it ({checked[i - 1]!r} s)")
    return SignalTableData(tuple(checked), tuple(zip(*columns)) if columns else tuple(() for _ in checked))


#: ModelStructure's `dependencies` of every output: none. In co-simulation they name the inputs
#: an output at a communication point depends on at that same point (direct feedthrough); an
#: obbcpg FMU's outputs change only in doStep (an input set acts from the next step on), so
#: they depend on no input directly (docs/fmus.md, "ModelStructure").
NO_FEEDTHROUGH = ""


def model_version() -> str:
    """modelDescription's version: the obbcpg package's."""
    from importlib.metadata import version

    return version("obbcpg")


def generation_tool(flavour: str) -> str:
    """modelDescription's generationTool: obbcpg with its version, and how the flavour is made."""
    return f"obbcpg {model_version()} ({flavour})"


def generation_time() -> str:
    """modelDescription's generationDateAndTime: now, UTC, to the second (ISO 8601)."""
    from datetime import datetime, timezone

    return datetime.now(timezone.utc).isoformat(timespec="seconds").replace("+00:00", "Z")


def choices_of(description: str) -> tuple[str, ...] | None:
    """The choices at the end of a String's description (CHOICES), None without them."""
    found = _CHOICES_AT_END.search(description)
    return tuple(found.group(1).split(", ")) if found else None


def limit_text(low: float | int | None, high: float | int | None) -> str:
    """What min and max allow, as a person writes it: ">= 1", "> 0", "in [0, 1]", "> 0 and < 1"."""
    def bound(value, toward: float, inclusive: str, exclusive: str) -> str:
        nearest = math.nextafter(value, toward) if isinstance(value, float) else value
        if nearest != value and float(nearest).is_integer():  # the double next to a whole number
            return f"{exclusive} {nearest:g}"
        return f"{inclusive} {value!r}"
    parts = [bound(low, -math.inf, ">=", ">")] if low is not None else []
    parts += [bound(high, math.inf, "<=", "<")] if high is not None else []
    if len(parts) == 2 and parts[0].startswith(">=") and parts[1].startswith("<="):
        return f"in [{low!r}, {high!r}]"
    return " and ".join(parts)


def limit_refusal(value: Any, low: float | int | None, high: float | int | None,
                  choices: tuple[str, ...] | None) -> str | None:
    """Why `value` is outside the limits low..high (inclusive) or the choices, None when it is not."""
    if choices is not None and value not in choices:
        return f"must be one of {', '.join(choices)}"
    if (low is not None and value < low) or (high is not None and value > high):
        return f"must be {limit_text(low, high)}"
    return None


@lru_cache(maxsize=None)
def network_file(path: str) -> NetworkModel:
    """A network file, read (and checked) once per process."""
    return load(Path(path))


def _fail(where: str, message: str) -> ValueError:
    return ValueError(f"{where}: {message}")


def _variability(causality: str, kind: str, check: str | None) -> str:
    if causality == "parameter":
        return "fixed"
    if causality == "input":
        return "continuous" if kind == "Real" else "discrete"
    return "continuous" if check == "continuous" else "discrete"


def _typed(value: Any, kind: str, where: str) -> Any:
    python = TYPES[kind]
    if python is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if type(value) is not python:
        raise _fail(where, f"start = {value!r} is not a {kind}")
    return value


def _leg_parameter_entries(path: Path) -> list[dict]:
    """One parameter entry per leg-model parameter: value, unit, meaning and source."""
    params = leg_model.load_leg_params(path)
    sources = leg_model.parameter_sources(path)
    return [{"name": name, "causality": "parameter", "type": "Real", "start": value,
             "unit": leg_model.UNITS[name], "description": f"{leg_model.MEANINGS[name]}. Default: {sources[name]}",
             **_leg_parameter_limits(name)}
            for name, value in params.as_dict().items()]


def _leg_parameter_limits(name: str) -> dict[str, float]:
    """min and max of one leg parameter: the rules of core.legs.check_parameter (> 0 for the
    physical ones, a length within MAX_LENGTH, the command threshold strictly inside 0..1)."""
    limits = {}
    if name in leg_model.LENGTHS:
        limits = {"min": -leg_model.MAX_LENGTH, "max": leg_model.MAX_LENGTH}
    if name in leg_model.POSITIVE:
        limits["min"] = ABOVE_ZERO
    if name == "command_threshold":
        limits = {"min": ABOVE_ZERO, "max": math.nextafter(1.0, 0.0)}
    return limits


def _fill(entry: dict, words: dict[str, str], at: str) -> dict:
    """The entry with the network's words put into its name, description, start (a String's, or
    an Integer's given as a word) and choices ("{presets}": each preset)."""
    out = dict(entry)
    for key in ("name", "description", "start"):
        if isinstance(out.get(key), str):
            out[key] = _format(out[key], key, words, at)
    if out.get("type") == "Integer" and isinstance(out.get("start"), str) and out["start"].isdigit():
        out["start"] = int(out["start"])
    if isinstance(out.get("choices"), list):
        out["choices"] = [choice for text in out["choices"] for choice in
                          (words["presets"].split(", ") if text == "{presets}" and "presets" in words
                           else [_format(text, "choices", words, at)] if isinstance(text, str) else [text])]
    return out


def _format(text: str, key: str, words: dict[str, str], at: str) -> str:
    try:
        return text.format(**words)
    except (KeyError, IndexError, ValueError) as error:
        raise _fail(at, f"{key} = {text!r}: {{...}} names one of {', '.join(words)} ({error})") from None


def _expand(entries: list, legs: tuple[str, ...] | None, words: dict[str, str], leg_parameters: Path | None,
            where: str) -> list[dict]:
    out = []
    for i, entry in enumerate(entries):
        at = f"{where} variables[{i}]"
        if not isinstance(entry, dict):
            raise _fail(at, "must be a table")
        unknown = set(entry) - _KEYS
        if unknown:
            raise _fail(at, f"unknown key {sorted(unknown)[0]!r}")
        if entry.get("each") == "leg_parameter":
            if leg_parameters is None:
                raise _fail(at, "each = 'leg_parameter' needs leg_parameters in the manifest")
            out.extend(_leg_parameter_entries(leg_parameters))
        elif "{leg}" in str(entry.get("name", "")):
            if legs is None:
                raise _fail(at, "{leg} in a name needs a network in the manifest")
            out.extend(_fill(entry, {**words, "leg": leg}, at) for leg in legs)
        elif "each" in entry:
            raise _fail(at, f"each = {entry['each']!r}: only 'leg_parameter' is known")
        else:
            out.append(_fill(entry, words, at))
    return out


def _variable(entry: dict, vr: int, where: str) -> Variable:
    at = f"{where} {entry.get('name', '?')}"
    name, causality, kind = entry.get("name"), entry.get("causality"), entry.get("type")
    if not isinstance(name, str) or not name.isidentifier():
        raise _fail(at, f"name = {name!r}: must be an identifier")
    if not isinstance(causality, str) or causality not in CAUSALITIES:
        raise _fail(at, f"causality = {causality!r}: must be one of {', '.join(CAUSALITIES)}")
    if not isinstance(kind, str) or kind not in TYPES:
        raise _fail(at, f"type = {kind!r}: must be one of {', '.join(TYPES)}")
    unit = entry.get("unit")
    if unit is not None and (kind != "Real" or not isinstance(unit, str) or unit not in UNITS):
        raise _fail(at, f"unit = {unit!r}: only Reals carry a unit, one of {', '.join(UNITS)}")
    check = entry.get("check")
    if causality == "output" and check not in CHECKS:
        raise _fail(at, f"check = {check!r}: an output needs one of {', '.join(CHECKS)}")
    if causality != "output" and check is not None:
        raise _fail(at, "check is for outputs only")
    if check in ("held", "continuous", "contact") and kind != "Real":
        raise _fail(at, f"check = {check!r} needs a Real")
    start = _typed(entry.get("start"), kind, at)
    low, high, choices = _limits(entry, kind, causality, at)
    refusal = limit_refusal(start, low, high, choices) if causality != "output" else None
    if refusal:
        raise _fail(at, f"start = {start!r} {refusal}")
    description = str(entry.get("description", "")) + (CHOICES.format(", ".join(choices)) if choices else "")
    return Variable(name=name, type=kind, causality=causality, variability=_variability(causality, kind, check),
                    start=start, unit=unit, description=description, vr=vr, check=check, min=low, max=high,
                    choices=choices)


def _limits(entry: dict, kind: str, causality: str, at: str):
    """(min, max, choices) of a variable's entry, each None when not given; ValueError for a
    min or max not of its Real or Integer type, min > max, choices not Strings or on a non-String."""
    if causality == "output" and any(key in entry for key in ("min", "max", "choices")):
        raise _fail(at, "min, max and choices are for parameters and inputs (what the model accepts)")
    low, high = (entry.get(key) for key in ("min", "max"))
    for key, value in (("min", low), ("max", high)):
        number = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if value is not None and not (kind == "Real" and number or kind == "Integer" and type(value) is int):
            raise _fail(at, f"{key} = {value!r}: limits are for Reals and Integers, a finite number of its type")
    low, high = (TYPES[kind](value) if value is not None else None for value in (low, high))
    if low is not None and high is not None and low > high:
        raise _fail(at, f"min = {low!r} is above max = {high!r}")
    choices = entry.get("choices")
    if choices is not None:
        if kind != "String" or not isinstance(choices, list) or not choices \
                or not all(isinstance(c, str) and c and ", " not in c and ")" not in c for c in choices):
            raise _fail(at, f"choices = {choices!r}: a String's choices are a list of texts (no ', ' nor ')')")
        choices = tuple(choices)
    return low, high, choices


def load_declaration(folder: str | Path, data_root: str | Path | None = None,
                     shared: Path | None = None) -> FmuDeclaration:
    """Read `folder/fmu.toml`; the files it names are found under `data_root` (default: the
    repository, two folders up: fmu_src/<Name>/ -> .), its `variables_from` beside the folder
    or else, by file name, in `shared` (a folder). ValueError naming the file and entry."""
    folder = Path(folder)
    path = folder / MANIFEST
    root = Path(data_root) if data_root is not None else folder.resolve().parent.parent
    data = read_toml(path, "FMU manifest")
    where = str(path)
    name = data.get("model_name")
    if not isinstance(name, str) or not name.isidentifier():
        raise _fail(where, f"model_name = {name!r}: must be an identifier")
    try:
        entry = kind_named(data.get("kind"))
    except ValueError as error:
        raise _fail(where, str(error)) from None
    kind = entry.name
    _check_kind_keys(data, entry, where)
    for key in ("network", "variables_from", "leg_parameters", "mjcf"):
        if not isinstance(data.get(key, ""), str):
            raise _fail(where, f"{key} = {data[key]!r}: give a file name")
    carried = data.get("data", [])
    if not isinstance(carried, list) or not all(isinstance(x, str) for x in carried):
        raise _fail(where, f"data = {carried!r}: give a list of file names")
    if not isinstance(data.get("variables", []), list):
        raise _fail(where, f"variables = {data['variables']!r}: give [[variables]] tables")
    network = data.get("network")
    legs = leg_model.LEGS if entry.legs == LEG_MODEL else None  # the leg model's own six legs
    words = {}
    if network:
        net = network_file(str(root / network))
        legs = net.legs
        first = net.preset(net.preset_names[0])
        words = {"network": network, "presets": ", ".join(net.preset_names), "first_preset": net.preset_names[0],
                 **{f"first_r_{group}": str(r) for group, r in first.r_by_group.items()}}
    entries = list(data.get("variables", []))
    shared_file = data.get("variables_from")
    found = None
    if shared_file:
        beside = folder / shared_file
        found = beside if beside.exists() or shared is None else shared / Path(shared_file).name
        more = read_toml(found, "shared variables").get("variables", [])
        if not isinstance(more, list):
            raise _fail(str(found), f"variables = {more!r}: give [[variables]] tables")
        entries = more + entries
    leg_parameters = data.get("leg_parameters")
    entries = _expand(entries, legs, words, root / leg_parameters if leg_parameters else None, where)
    variables = tuple(_variable(entry, vr, where) for vr, entry in enumerate(entries))
    names = [v.name for v in variables]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate:
        raise _fail(where, f"variable {duplicate!r} is declared twice")
    table = _signal_table(data["table"], variables, where) if "table" in data else None
    carried = tuple(carried)
    mjcf = data.get("mjcf")
    for needed in (network, leg_parameters, mjcf):
        if needed and needed not in carried:
            raise _fail(where, f"{needed} must be listed in data (the FMU reads it at run time)")
    return FmuDeclaration(model_name=name, kind=kind, description=str(data.get("description", "")), folder=folder,
                          data=carried, network=network, leg_parameters=leg_parameters, variables=variables,
                          mjcf=mjcf, table=table,
                          default_experiment=_default_experiment(data.get("default_experiment"), where), legs=legs,
                          shared_file=found)


def _check_kind_keys(data: dict, kind: Kind, where: str) -> None:
    """ValueError naming the first key of fmi.kinds.KEYS the kind needs and the manifest lacks,
    or one the manifest gives and the kind has none of."""
    for key in kind.required:
        if key not in data:
            raise _fail(where, f"{kind.noun} needs {KEYS[key]}")
    for key in KEYS:
        if key in data and key not in kind.keys:
            having = [k.name for k in REGISTRY.values() if key in k.keys]
            raise _fail(where, f"{key}: kind {kind.name!r} has none (only kind {' or '.join(having)})")


def _default_experiment(table: Any, where: str) -> tuple[float, float, float] | None:
    """(start, stop, step) in s of a manifest's [default_experiment], None without one."""
    if table is None:
        return None
    at = f"{where} default_experiment"
    if not isinstance(table, dict) or set(table) - {"start", "stop", "step"}:
        raise _fail(at, "must be a table of start, stop and step (s)")
    values = []
    for key in ("start", "stop", "step"):
        value = table.get(key, 0.0 if key == "start" else None)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise _fail(at, f"{key} = {value!r}: must be a finite number of seconds")
        values.append(float(value))
    start, stop, step = values
    if not stop > start or not 0 < step <= stop - start:
        raise _fail(at, f"start = {start!r}, stop = {stop!r}, step = {step!r}: need start < stop and "
                        f"0 < step <= stop - start")
    return start, stop, step
