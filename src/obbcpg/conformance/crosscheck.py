"""The reference-trace files in the FMI Cross-Check layout, and the kind of every signal
(docs/conformance.md).

Beside a scenario `scenarios/NAME.toml`:
- `NAME_ref.csv`: a header of signal names (`instance.variable`), `time` first, comma
  separated, one row per reference sample, times increasing; Booleans and the 0/1 neuron
  outputs and contacts as 0/1, Integers as whole numbers.
- `NAME_ref.opt`: one `Key, value` line each, all numbers (fmpy's `read_ref_opt_file`
  reads it): `StartTime`, `StopTime`, `StepSize` (s, the communication step), `RelTol`
  (the Cross-Check field), and ours: `AbsTol`, `RangeTol`, `TimeTol`.
- `NAME_jacobi_ref.csv`, `NAME_jacobi_noinit_ref.csv` (or `NAME_gauss_seidel_ref.csv` for a
  Jacobi scenario), for scenarios with connections: the same signals under each other
  coupling semantics a correct fixed-step master may use (SEMANTICS); `NAME_ref.csv` is
  the scenario's own. They share `NAME_ref.opt`.
- `NAME_in.csv` (when the scenario schedules inputs): the inputs as a time table, a
  repeated time making a step change; the second row of a pair is in force for the
  communication step that starts at that time.
- `NAME_ref.digest`: what the references were made from (made_from), a file of its own so
  that no Cross-Check reader of the .opt meets a field it does not know.

Signal kinds, declared per FMU output (`check` in fmu_src/<Name>/fmu.toml): `discrete` signals are
compared exactly and held between samples, `held` Reals (the CPG's potentials,
thresholds and weights, which change only at updates) are held and compared within the
tube, `continuous` Reals are interpolated linearly and compared within the tube.
`contact` signals (a physics engine's 0/1 foot contacts, which may chatter at a touchdown)
are held and compared at every recorded point of the span: a run passes when they differ
at no more than CONTACT_TOL of those points.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
from array import array
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.files import read_toml, replace_atomically
# A coupling semantics of a fixed-step master is one of its coupling algorithms: every one has
# a reference trace (SEMANTICS), the scenario's own (semantics_of) in NAME_ref.csv.
from ..cosim.coupling import COUPLINGS as SEMANTICS, Coupling as Semantics, coupling_of as semantics_of
from ..cosim.recorder import write_csv
from ..fmi.catalog import declaration_of
from ..paths import DATA

#: Our tolerance fields in the .opt file, with the values `obbcpg refs` writes.
#: Tube half-width of a signal: AbsTol + RangeTol * (max - min of its reference samples).
ABS_TOL = 1e-6
RANGE_TOL = 1e-5
#: Two times are the same when they differ by at most TimeTol * max(|t|, StepSize).
TIME_TOL = 1e-9
#: Contact signals: the largest fraction of recorded points at which a run's contact
#: may differ from the reference's. 2 %: a touchdown or lift-off one step early or late
#: at one step in 50 passes; a leg stepping in another phase (half its points) fails.
CONTACT_TOL = 0.02
#: The Cross-Check RelTol: the relative tolerance a variable-step solver should use. Our
#: FMUs integrate with fixed internal steps, so it changes nothing for them; the checker
#: does not read it.
REL_TOL = 1e-6
OPT_FIELDS = ("StartTime", "StopTime", "StepSize", "RelTol", "AbsTol", "RangeTol", "TimeTol")


def _scenario_table(path: Path) -> dict:
    return read_toml(path, "scenario")


def scenario_semantics(scenario: str | Path) -> Semantics:
    """The semantics a scenario file's own master uses ([experiment] algorithm, initial_exchange)."""
    experiment = _scenario_table(Path(scenario)).get("experiment", {})
    return semantics_of(experiment.get("algorithm", "gauss-seidel"), experiment.get("initial_exchange", True))


def record_interval(scenario: str | Path, step: float) -> float:
    """The interval (s) a scenario file records at: its record.interval, else `step`."""
    return float(_scenario_table(Path(scenario)).get("record", {}).get("interval", step))


def signal_kinds(scenario: str | Path) -> dict[str, str]:
    """`instance.variable` -> kind of every output of a scenario file's instances, from the
    declarations of their FMUs (fmu_src/<Name>/fmu.toml, `check`). An instance is matched to
    its FMU by the file's name, which is the model name; the FMU need not be built."""
    instances = _scenario_table(Path(scenario)).get("instances", {})
    kinds = {}
    for name, table in instances.items():
        fmu = table.get("fmu") if isinstance(table, dict) else None
        declaration = declaration_of(Path(str(fmu)).stem) if fmu else None
        if declaration is not None:
            kinds.update({f"{name}.{variable}": kind for variable, kind in declaration.checks.items()})
    return kinds


def _digest(value) -> str:
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def _model(model_name: str) -> dict | None:
    """What the references take of one of our FMUs: its kind, its variables' names, types,
    causalities, start values and checks, its table, the bytes of its data files."""
    declaration = declaration_of(model_name)
    if declaration is None:
        return None
    files = sorted({f for f in (*declaration.data, declaration.network, declaration.leg_parameters,
                                declaration.mjcf) if f})
    return {"kind": declaration.kind, "table": declaration.table,
            "variables": [(v.name, v.type, v.causality, v.start, v.check) for v in declaration.variables],
            "data": {f: hashlib.sha256((DATA / f).read_bytes().replace(b"\r\n", b"\n")).hexdigest() for f in files}}


def made_from(scenario: str | Path) -> dict[str, str]:
    """{"scenario": digest, "models": digest} of scenario file `scenario`: its tables as read
    (comments and layout aside, an instance's fmu by its model name, wherever the file is),
    and what the references take of the FMUs its instances name (_model)."""
    table = _scenario_table(Path(scenario))
    models = set()
    for inst in table.get("instances", {}).values():
        if isinstance(inst, dict) and "fmu" in inst:
            inst["fmu"] = Path(str(inst["fmu"])).stem
            models.add(inst["fmu"])
    return {"scenario": _digest(table), "models": _digest({name: _model(name) for name in sorted(models)})}


@dataclass(frozen=True)
class Files:
    """The reference files of one scenario."""

    ref: Path
    opt: Path
    inputs: Path
    digest: Path

    @classmethod
    def beside(cls, scenario: str | Path, folder: str | Path | None = None) -> "Files":
        """The files of scenario file `scenario` (NAME.toml), in its folder or in `folder`."""
        scenario = Path(scenario)
        where = Path(folder) if folder is not None else scenario.parent
        name = scenario.stem
        return cls(where / f"{name}_ref.csv", where / f"{name}_ref.opt", where / f"{name}_in.csv",
                   where / f"{name}_ref.digest")

    def ref_for(self, semantics: Semantics, own: Semantics) -> Path:
        """The reference trace under `semantics`: NAME_ref.csv for the scenario's `own`, else
        NAME_<tag>_ref.csv."""
        if semantics == own:
            return self.ref
        return self.ref.with_name(self.ref.name.removesuffix("_ref.csv") + f"_{semantics.tag}_ref.csv")


@dataclass(frozen=True)
class Table:
    """Samples of named signals: `values[row, column]` at `time[row]` (s)."""

    names: tuple[str, ...]
    time: np.ndarray
    values: np.ndarray
    source: str  #: the file (or run) it came from, for messages
    header: tuple[str, ...] | None = None  #: every column of the file, when only some were kept

    def column(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]

    def columns(self) -> dict[str, np.ndarray]:
        """Every column, by name."""
        return dict(zip(self.names, self.values.T))


@dataclass(frozen=True)
class Options:
    """The .opt fields (s, and the tolerances)."""

    start: float
    stop: float
    step: float
    rel_tol: float
    abs_tol: float
    range_tol: float
    time_tol: float

    def same_time(self, t: float) -> float:
        """The time tolerance at t (s): TimeTol * max(|t|, StepSize)."""
        return self.time_tol * max(abs(t), self.step)


# -- writing ---------------------------------------------------------------------------
def write_table(table: Table, path: Path, kinds: dict[str, str]) -> Path:
    """The table as CSV (`recorder.write_csv`): discrete signals as whole numbers, the others as
    the shortest text that reads back to the same double. `kinds`: name -> signal kind."""
    return write_csv(path, table.names, table.time, table.values,
                     [kinds[n] in ("discrete", "contact") for n in table.names])


def write_options(options: Options, path: Path) -> Path:
    values = (options.start, options.stop, options.step, options.rel_tol, options.abs_tol, options.range_tol,
              options.time_tol)
    with replace_atomically(path) as out:
        out.write("".join(f"{key}, {value!r}\n" for key, value in zip(OPT_FIELDS, values)))
    return Path(path)


def write_made_from(scenario: str | Path, path: Path) -> Path:
    """NAME_ref.digest: `Key, digest` lines of made_from(scenario)."""
    with replace_atomically(path) as out:
        out.write(f"# what obbcpg refs made the references of {Path(scenario).name} from: obbcpg check compares\n")
        out.write("".join(f"{key}, {value}\n" for key, value in made_from(scenario).items()))
    return Path(path)


# -- reading ---------------------------------------------------------------------------
def read_made_from(path: Path) -> dict[str, str] | None:
    """The digests of a NAME_ref.digest file, None when there is none (references of an
    older obbcpg)."""
    try:
        lines = Path(path).read_text().splitlines()
    except FileNotFoundError:
        return None
    pairs = (line.partition(",") for line in lines if line.strip() and not line.startswith("#"))
    return {key.strip(): value.strip() for key, _, value in pairs}


def read_options(path: str | Path) -> Options:
    """Read a .opt file; ValueError naming the file and the line or field."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"{path}: no such reference options file; run `obbcpg refs --update` for its scenario") from None
    found: dict[str, float] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        key, comma, value = line.partition(",")
        try:
            found[key.strip()] = float(value)
        except ValueError:
            found[key.strip()] = math.nan
        if not comma or not math.isfinite(found[key.strip()]):
            raise ValueError(f"{path}: line {number} {line.strip()!r}: write 'Key, number'")
    missing = [key for key in OPT_FIELDS if key not in found]
    if missing:
        raise ValueError(f"{path}: no {missing[0]} (needs {', '.join(OPT_FIELDS)})")
    options = Options(*(found[key] for key in OPT_FIELDS))
    if not options.stop > options.start:
        raise ValueError(f"{path}: StopTime = {options.stop!r} must be after StartTime = {options.start!r}")
    if not options.step > 0:
        raise ValueError(f"{path}: StepSize = {options.step!r} must be > 0 s")
    for key in ("AbsTol", "RangeTol", "TimeTol"):
        if found[key] < 0:
            raise ValueError(f"{path}: {key} = {found[key]!r} must be >= 0")
    return options


def _number(text: str) -> float:
    """A CSV cell as a number: decimal or exponent notation, or true/false (1/0)."""
    word = text.strip()
    lower = word.lower()
    if lower in ("true", "false"):
        return 1.0 if lower == "true" else 0.0
    value = float(word)  # ValueError on anything else
    if not math.isfinite(value):
        raise ValueError(word)
    return value


def read_table(path: str | Path, rename: dict[str, str] | None = None, instance: str | None = None,
               keep: Collection[str] | None = None) -> Table:
    """Read a CSV result or reference: header row, time first, then one row per sample.

    Quoted names (fmpy's style) are fine. `rename` maps a column's name in the file to the
    signal name it stands for; `instance` prefixes `instance.` to names without a dot
    (after renaming). Times must not decrease (a repeated time is an event: the later row
    holds the value after it). ValueError, naming the file and the line, on anything else.
    With `keep`, every cell is checked but only those columns are kept: the file is
    streamed, so memory grows with the kept columns only (8 bytes a cell).
    """
    path = Path(path)
    rename = rename or {}
    try:
        stream = open(path, newline="")
    except FileNotFoundError:
        raise ValueError(f"{path}: no such result file") from None
    with stream:
        rows = csv.reader(stream)
        try:
            header = next(rows)
        except StopIteration:
            raise ValueError(f"{path}: empty; expected a header row of signal names, time first") from None
        except (csv.Error, UnicodeDecodeError) as error:
            raise ValueError(f"{path}: line 1: not CSV ({error})") from None
        header = [cell.strip() for cell in header]
        if not any(header):
            raise ValueError(f"{path}: empty first line; expected a header row of signal names, time first")
        if len(header) < 2 or not header[0]:
            raise ValueError(f"{path}: line 1: expected a header of signal names, time first, comma separated "
                             f"(got {','.join(header)!r})")
        if header[0] in rename:
            raise ValueError(f"{path}: mapping {header[0]}={rename[header[0]]}: column {header[0]!r} is the file's "
                             f"time (its first column); map the columns of signals")
        unknown = sorted(set(rename) - set(header[1:]))
        if unknown:
            raise ValueError(f"{path}: mapping {unknown[0]}={rename[unknown[0]]}: no column {unknown[0]!r} "
                             f"in the file (columns: {', '.join(header[1:])})")
        names = []
        for name in header[1:]:
            name = rename.get(name, name)
            if instance and "." not in name:
                name = f"{instance}.{name}"
            if name in names:
                raise ValueError(f"{path}: line 1: column {name!r} appears twice")
            names.append(name)
        kept = [c for c, name in enumerate(names) if keep is None or name in keep]
        data = array("d")  # time and the kept cells of each row, row after row
        previous = None
        try:
            for line, cells in enumerate(rows, start=2):
                if not cells or all(not c.strip() for c in cells):
                    continue
                if len(cells) != len(header):
                    raise ValueError(f"{path}: line {line}: {len(cells)} cells, the header has {len(header)}")
                row = []
                for column, cell in zip(header, cells):
                    try:
                        row.append(_number(cell))
                    except ValueError:
                        raise ValueError(f"{path}: line {line}, column {column}: {cell!r} is not a finite number") \
                            from None
                if previous is not None and row[0] < previous:
                    raise ValueError(f"{path}: line {line}: time {cells[0].strip()} s is before the previous "
                                     f"row's {previous!r} s; times must increase")
                previous = row[0]
                data.append(row[0])
                data.extend(row[c + 1] for c in kept)
        except (csv.Error, UnicodeDecodeError) as error:
            raise ValueError(f"{path}: line {rows.line_num}: not CSV ({error})") from None
    if not data:
        raise ValueError(f"{path}: no data rows after the header")
    table = np.frombuffer(data, dtype=float).reshape(-1, len(kept) + 1)
    return Table(tuple(names[c] for c in kept), table[:, 0].copy(), table[:, 1:].copy(), str(path),
                 None if keep is None else tuple(names))
