"""Sweep files: a base plus axes, read and checked before any run starts (docs/sweeps.md).

A sweep runs one base many times with some values changed. The base is either a
co-simulation scenario (`scenario = FILE`: the axes name `instance.variable` start
values, as in [instances.NAME.parameters]) or the CPG network core without FMI
(`network = FILE`, `updates = N`: the axes name `r_<group>`, `gait` (a preset) and
`potentials`). [grid] gives each axis a list of values and the runs are every
combination; [random] draws `runs` values of each of its axes from a seed, and every
grid cell gets the same draws. Runs are numbered grid cell first, then draw.

Every problem is a ValueError of one line naming the file, the entry and the value.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from ..core.files import TomlReader, read_toml, suggest
from ..core.network import NetworkModel, load
from ..core.transition import with_targets
from ..cosim import memory
from ..cosim.scenario import TOP_HINT, TOP_KEYS, coerce, load_scenario
from ..cosim.system import Scenario
from ..fmi.catalog import network_of

_TOP_KEYS = {"description", "scenario", "network", "updates", "grid", "random", "plot"}
_RANDOM_KEYS = {"runs", "seed", "draw"}
_DISTRIBUTIONS = ("uniform", "integers", "choice")
_PLOT_KEYS = {"kind", "x", "y", "panels", "by"}
PLOT_KINDS = ("gait_map", "outcomes", "physics_map")
#: Digits of a drawn start potential: M_a = k / 10**6, so M_a + M_b is exactly 1.
POTENTIAL_DIGITS = 6
#: Bounds of a sweep, checked when it is read (before the run list is made): runs
#: (grid cells x draws; the results file and the run list grow with them) and, for a
#: network base, updates per run (a run holds every update's outputs).
MAX_RUNS = 100_000
MAX_UPDATES = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept variable: grid `values`, or a random `distribution` over `bounds`."""

    name: str  #: `instance.variable` (scenario base) or r_<group> / gait / potentials (network base)
    values: tuple | None = None
    distribution: str | None = None
    bounds: tuple | None = None


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file: the base, the axes and the runs they make."""

    path: Path
    name: str
    description: str
    scenario: Scenario | None  #: the base, when it is a co-simulation
    network: NetworkModel | None  #: the base, when it is the network core
    updates: int  #: network base: updates per run
    base: dict[str, Any]  #: network base: r_<group> and gait of the base run
    grid: tuple[Axis, ...]
    random: tuple[Axis, ...]
    draws: int  #: random draws per grid cell (1 when there is no [random])
    seed: int
    plot: dict[str, Any]

    @property
    def count(self) -> int:
        return math.prod(len(a.values) for a in self.grid) * self.draws

    def parameter_columns(self) -> list[str]:
        """The CSV columns that hold a run's swept values, in order."""
        columns = [a.name for a in self.grid]
        for a in self.random:
            if a.name == "potentials":
                columns += [f"M_{self.network.topology.edge_name(e)}" for e in range(len(self.network.topology.edges))]
            else:
                columns.append(a.name)
        return columns

    def runs(self) -> list[tuple[int, dict[str, Any]]]:
        """(run number, {axis name: value}) of every run; potentials are one (M_a, M_b) pair per edge."""
        rng = np.random.default_rng(self.seed)
        drawn = [{a.name: _draw(a, rng, self.network) for a in self.random} for _ in range(self.draws)]
        out = []
        cells = itertools.product(*(a.values for a in self.grid))
        for c, cell in enumerate(cells):
            for d, values in enumerate(drawn):
                out.append((c * self.draws + d, dict(zip((a.name for a in self.grid), cell)) | values))
        return out

    def cells(self, values: dict[str, Any]) -> list[Any]:
        """A run's values as the cells of `parameter_columns` (potentials: the M_a of each edge)."""
        cells = []
        for name in [a.name for a in self.grid] + [a.name for a in self.random]:
            value = values[name]
            cells += [float(m_a) for m_a, _ in value] if name == "potentials" else [value]
        return cells


def _draw(axis: Axis, rng: np.random.Generator, network: NetworkModel | None):
    if axis.name == "potentials":
        lo, hi = (round(x * 10 ** POTENTIAL_DIGITS) for x in axis.bounds)
        ks = rng.integers(lo, hi, endpoint=True, size=len(network.topology.edges))
        return tuple((Fraction(int(k), 10 ** POTENTIAL_DIGITS), 1 - Fraction(int(k), 10 ** POTENTIAL_DIGITS))
                     for k in ks)
    if axis.distribution == "uniform":
        return float(rng.uniform(*axis.bounds))
    if axis.distribution == "integers":
        return int(rng.integers(axis.bounds[0], axis.bounds[1], endpoint=True))
    return axis.bounds[int(rng.integers(len(axis.bounds)))]


def load_sweep(path: str | Path, fmus: str | None = None, build_missing: bool = False) -> Sweep:
    """Read and check a sweep file (format: docs/sweeps.md); the base scenario is loaded too, its
    FMUs in flavour `fmus` (as load_scenario's, and `build_missing`; default: the scenario's `fmus`)."""
    path = Path(path)
    reader = TomlReader(path, None, TOP_KEYS, TOP_HINT)  # the hint on a scenario's top-level keys, as ever
    data = read_toml(path, "sweep")
    description = reader.description(data, _TOP_KEYS)
    scenario = network = None
    updates = 0
    base: dict[str, Any] = {}
    if ("scenario" in data) == ("network" in data):
        raise reader.fail("give the base: scenario = FILE (a co-simulation) or network = FILE (the CPG core), one of them")
    if "scenario" in data:
        if "updates" in data:
            raise reader.fail("updates: only for a network base (a scenario sets its own stop time)")
        scenario = load_scenario(_file(reader, data, "scenario"), fmus=fmus, build_missing=build_missing)
        check = lambda name, value, where: _check_scenario_value(reader, scenario, name, value, where)
    else:
        network = load(_file(reader, data, "network"))
        updates = data.get("updates")
        if isinstance(updates, bool) or not isinstance(updates, int) or not 4 <= updates <= MAX_UPDATES:
            raise reader.fail(f"updates = {updates!r}: give the updates per run, a whole number 4..{MAX_UPDATES}")
        first = network.preset(network.preset_names[0])
        base = {f"r_{g}": r for g, r in first.r_by_group.items()} | {"gait": first.name}
        check = lambda name, value, where: _check_network_value(reader, network, name, value, where)
    grid = _read_grid(reader, data.get("grid", {}), check)
    random, draws, seed = _read_random(reader, data.get("random"), check, network, {a.name for a in grid})
    if not grid and not random:
        raise reader.fail("nothing to sweep: give [grid] values or [random] draws")
    _check_count(reader, grid, draws if random else 0)
    sweep = Sweep(path, path.stem, description, scenario, network, updates, base, grid, random, draws, seed,
                  _read_plot(reader, data.get("plot", {}), [a.name for a in grid + random]))
    columns = len(sweep.parameter_columns()) + 1  # and the run number
    try:  # the run list and the runs' expected cells (ResultsTable) hold a value per run and column
        memory.check(8 * sweep.count * columns, f"{sweep.count} runs x {columns} columns", "fewer runs or fewer "
                     "swept values")
    except ValueError as error:
        raise reader.fail(str(error)) from None
    return sweep


def _check_count(reader: TomlReader, grid: tuple[Axis, ...], draws: int) -> None:
    """ValueError naming the entries when grid cells x draws exceed MAX_RUNS."""
    runs = math.prod(len(a.values) for a in grid) * (draws or 1)
    if runs > MAX_RUNS:
        parts = ([f"grid {' x '.join(str(len(a.values)) for a in grid)}"] if grid else []) + \
            ([f"random.runs = {draws}"] if draws else [])
        raise reader.fail(f"{' x '.join(parts)} = {runs} runs; at most {MAX_RUNS} in one sweep")


def _file(reader: TomlReader, data: dict, key: str) -> Path:
    text = data[key]
    if not isinstance(text, str):
        raise reader.fail(f"{key} = {text!r}: give a file name (relative to the sweep file's folder)")
    path = (reader.path.parent / text).resolve()
    if not path.is_file():
        raise reader.fail(f"{key} = {text!r}: no such file ({path})")
    return path


def _check_scenario_value(reader: TomlReader, scenario: Scenario, name: str, value: Any, where: str) -> Any:
    instance, dot, variable = name.partition(".")
    if not dot or instance not in scenario.instances:
        raise reader.fail(f"{where}: {name!r} must be instance.variable of an instance of the scenario"
                          f"{suggest(instance, scenario.instances)}")
    inst = scenario.instances[instance]
    v = inst.variables.get(variable)
    if v is None:
        raise reader.fail(f"{where}: {inst.model_name} ({instance}) has no variable {variable!r}"
                          f"{suggest(variable, inst.variables)}")
    if v.causality not in ("parameter", "input") or v.variability == "constant":
        raise reader.fail(f"{where}: {v.path} is {v.causality}; only parameters and inputs take start values")
    try:
        value = coerce(v, value, where, limits=False)  # a run outside the limits is a failed row of its own
    except ValueError as error:
        raise reader.fail(str(error)) from None
    net = network_of(inst.model_name) if variable == "gait" else None
    if net is not None and value not in net.preset_names:
        raise reader.fail(f"{where} = {value!r}: no preset of {inst.model_name}; valid: {', '.join(net.preset_names)}")
    return value


def _check_network_value(reader: TomlReader, network: NetworkModel, name: str, value: Any, where: str) -> Any:
    known = [f"r_{g}" for g in network.groups] + ["gait"]
    if name not in known:
        raise reader.fail(f"{where}: {name!r} is not a variable of the network base{suggest(name, known)}")
    if name == "gait":
        if value not in network.preset_names:
            raise reader.fail(f"{where} = {value!r}: no preset of {network.path.name}; valid: "
                              f"{', '.join(network.preset_names)}")
    elif isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise reader.fail(f"{where} = {value!r}: a reversibility is a whole number >= 1")
    return value


def _read_grid(reader: TomlReader, table: Any, check) -> tuple[Axis, ...]:
    if not isinstance(table, dict):
        raise reader.fail(f"grid = {table!r}: must be a [grid] table of variable = [values]")
    axes = []
    for name, values in table.items():
        where = f"grid.{name}"
        if not isinstance(values, list) or not values:
            raise reader.fail(f"{where} = {values!r}: give a non-empty list of values")
        checked = tuple(check(name, value, f"{where}[{i}]") for i, value in enumerate(values))
        if len(set(checked)) != len(checked):
            raise reader.fail(f"{where} = {values!r}: a value is repeated")
        axes.append(Axis(name, values=checked))
    return tuple(axes)


def _read_random(reader: TomlReader, table: Any, check, network, gridded: set[str]):
    if table is None:
        return (), 1, 0
    if not isinstance(table, dict):
        raise reader.fail(f"random = {table!r}: must be a [random] table with runs, seed and [random.draw]")
    reader.check_keys(table, _RANDOM_KEYS, "random")
    runs, seed = table.get("runs"), table.get("seed")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise reader.fail(f"random.runs = {runs!r}: give the number of draws, a whole number >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise reader.fail(f"random.seed = {seed!r}: give a whole number >= 0 (the same seed draws the same runs)")
    draw = table.get("draw")
    if not isinstance(draw, dict) or not draw:
        raise reader.fail("random.draw is missing: give variable = { uniform = [lo, hi] } (or integers, choice)")
    axes = []
    for name, spec in draw.items():
        where = f"random.draw.{name}"
        if name in gridded:
            raise reader.fail(f"{where}: {name} is already a [grid] axis")
        if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in _DISTRIBUTIONS:
            raise reader.fail(f"{where} = {spec!r}: write {{ uniform = [lo, hi] }}, {{ integers = [lo, hi] }} "
                              f"or {{ choice = [values] }}")
        kind, bounds = next(iter(spec.items()))
        if not isinstance(bounds, list) or not bounds or (kind != "choice" and len(bounds) != 2):
            raise reader.fail(f"{where}.{kind} = {bounds!r}: give " + ("a list of values" if kind == "choice" else "[lo, hi]"))
        if name == "potentials" and network is not None:
            if kind != "uniform" or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in bounds) \
                    or not 0 <= bounds[0] < bounds[1] <= 1:
                raise reader.fail(f"{where} = {spec!r}: potentials take {{ uniform = [lo, hi] }} with 0 <= lo < hi <= 1")
        elif kind == "choice":
            bounds = [check(name, value, f"{where}.choice[{i}]") for i, value in enumerate(bounds)]
        else:
            bounds = [check(name, value, f"{where}.{kind}[{i}]") for i, value in enumerate(bounds)]
            if kind == "integers" and not all(isinstance(x, int) for x in bounds):
                raise reader.fail(f"{where}.integers = {bounds!r}: the bounds must be whole numbers")
            if kind == "uniform" and not all(isinstance(x, float) for x in bounds):
                raise reader.fail(f"{where}.uniform: {name} is not Real; use integers or choice")
            if not bounds[0] < bounds[1]:
                raise reader.fail(f"{where}.{kind} = {bounds!r}: lo must be below hi")
        axes.append(Axis(name, distribution=kind, bounds=tuple(bounds)))
    return tuple(axes), runs, seed


def _read_plot(reader: TomlReader, table: Any, axes: list[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise reader.fail(f"plot = {table!r}: must be a [plot] table")
    if not table:
        return {}
    reader.check_keys(table, _PLOT_KEYS, "plot")
    if table.get("kind") not in PLOT_KINDS:
        raise reader.fail(f"plot.kind = {table.get('kind')!r}: must be one of {', '.join(PLOT_KINDS)}")
    needed = ("x", "y") if table["kind"] in ("gait_map", "physics_map") else ("by",)
    for key in needed + tuple(k for k in ("panels",) if k in table):
        if table.get(key) not in axes:
            raise reader.fail(f"plot.{key} = {table.get(key)!r}: must name a swept axis ({', '.join(axes)})")
    return dict(table)


def run_scenario_for(scenario: Scenario, values: dict[str, Any], fmus: dict[str, Path] | None = None) -> Scenario:
    """The base scenario with a run's start values set (and each instance's FMU at `fmus[instance]`, if given);
    the transition signal of each reversibility its schedule asks for follows the new start values."""
    instances = {}
    for name, inst in scenario.instances.items():
        given = {v.name: (v, x) for v, x in inst.parameters}
        for key, value in values.items():
            instance, _, variable = key.partition(".")
            if instance == name:
                given[variable] = (inst.variables[variable], value)
        fmu = inst.fmu if fmus is None else fmus[name]
        instances[name] = replace(inst, parameters=tuple(given.values()), fmu=fmu)
    return with_targets(replace(scenario, instances=instances))
