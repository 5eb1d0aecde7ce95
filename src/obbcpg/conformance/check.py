"""Judging a run against a scenario's reference traces, and `obbcpg check` (docs/conformance.md).

The rules, per reference signal (kinds and tolerances: conformance.crosscheck):
- the result must hold every reference signal and cover the reference span
  [StartTime, StopTime], with no sample outside it (times compared within TimeTol);
- a result's value at time t is, for discrete and held signals, its last sample at or
  before t (sample and hold); for continuous signals, its sample at t if it has one,
  else the linear interpolation between its samples on either side;
- discrete signals must equal the reference exactly at every reference sample and at
  every result sample (the reference held between its samples: it has a row at every
  change), so a change at the wrong time fails even between reference rows;
- held and continuous signals must lie within the tube
  |result - reference| <= AbsTol + RangeTol * (max - min of the reference signal) at
  every reference sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .crosscheck import Files, Options, Table, read_options, read_table, signal_kinds


@dataclass(frozen=True)
class Reference:
    """A scenario's reference: the samples and the .opt options."""

    table: Table
    options: Options
    kinds: dict[str, str]  #: signal -> discrete, held or continuous

    @classmethod
    def of(cls, scenario: str | Path) -> "Reference":
        """The reference files beside scenario file `scenario`; ValueError naming a missing or bad one."""
        files = Files.beside(scenario)
        if not files.ref.is_file():
            raise ValueError(f"{files.ref}: no reference trace for {scenario}; run `obbcpg refs --update {scenario}`")
        options = read_options(files.opt)
        table = read_table(files.ref)
        kinds = signal_kinds(scenario)
        unknown = [name for name in table.names if name not in kinds]
        if unknown:
            raise ValueError(f"{files.ref}: signal {unknown[0]} is no declared output of the scenario's FMUs")
        return cls(table, options, kinds)


@dataclass(frozen=True)
class Verdict:
    """How one signal compares: the worst deviation, where, and whether it is within the rules."""

    signal: str
    kind: str
    tolerance: float  #: tube half-width, 0 for discrete
    worst: float  #: largest |result - reference|
    at: float | None  #: time (s) of the worst deviation (first one, for discrete)
    result_value: float | None
    reference_value: float | None
    failing: int  #: samples outside the rules
    samples: int  #: samples compared
    passed: bool

    def line(self) -> str:
        rule = "exact" if self.kind == "discrete" else f"tube {self.tolerance:.3g}"
        head = f"{self.signal:<22} {self.kind:<10} {rule:<15} {'pass' if self.passed else 'FAIL'}"
        if self.at is None:
            return f"{head}  worst deviation 0 over {self.samples} samples"
        first = " first" if self.kind == "discrete" else ""
        worst = (f"worst deviation {self.worst:.3g}{first} at t = {self.at:g} s (result {self.result_value:.10g}, "
                 f"reference {self.reference_value:.10g})")
        if self.passed:
            return f"{head}  {worst}"
        how = "differ" if self.kind == "discrete" else "outside the tube"
        return f"{head}  {self.failing} of {self.samples} samples {how}; {worst}"


def _tolerance(at: np.ndarray, options: Options) -> np.ndarray:
    return options.time_tol * np.maximum(np.abs(at), options.step)


def _hold(time: np.ndarray, values: np.ndarray, at: np.ndarray, options: Options) -> np.ndarray:
    """Sample and hold: the last sample at or before each time in `at` (within TimeTol)."""
    index = np.searchsorted(time, at + _tolerance(at, options), side="right") - 1
    return values[np.clip(index, 0, None)]


def _linear(time: np.ndarray, values: np.ndarray, at: np.ndarray, options: Options) -> np.ndarray:
    """The sample within TimeTol of each time if there is one (the last, after an event), else
    the linear interpolation between the samples on either side."""
    tol = _tolerance(at, options)
    index = np.clip(np.searchsorted(time, at + tol, side="right") - 1, 0, len(time) - 1)
    on_sample = np.abs(time[index] - at) <= tol
    _, first_of_reversed = np.unique(time[::-1], return_index=True)
    last = len(time) - 1 - first_of_reversed  # one sample per time, the last, for np.interp
    return np.where(on_sample, values[index], np.interp(at, time[last], values[last]))


def check_span(result: Table, options: Options) -> None:
    """ValueError when the result does not cover [StartTime, StopTime] or has a sample outside it."""
    t = result.time
    start_tol, stop_tol = options.same_time(options.start), options.same_time(options.stop)
    outside = np.flatnonzero((t < options.start - start_tol) | (t > options.stop + stop_tol))
    if len(outside):
        row = int(outside[0])
        raise ValueError(f"{result.source}: data row {row + 1}: time {float(t[row])!r} s is outside the reference span "
                         f"{options.start:g}..{options.stop:g} s")
    if t[0] > options.start + start_tol or t[-1] < options.stop - stop_tol:
        raise ValueError(f"{result.source}: covers t = {t[0]:g}..{t[-1]:g} s; the reference spans "
                         f"{options.start:g}..{options.stop:g} s")


def compare(reference: Reference, result: Table) -> list[Verdict]:
    """One verdict per reference signal (rules: module docstring). ValueError on bad input."""
    ref, options = reference.table, reference.options
    check_span(result, options)
    missing = [name for name in ref.names if name not in result.names]
    if missing:
        raise ValueError(f"{result.source}: no column for signal {missing[0]} (columns: {', '.join(result.names)}); "
                         f"rename with --map COLUMN={missing[0]} or prefix bare names with --instance")
    verdicts = []
    union = np.union1d(ref.time, result.time)
    for name in ref.names:
        kind = reference.kinds[name]
        expected, got = ref.column(name), result.column(name)
        if kind == "discrete":
            at = union
            want = _hold(ref.time, expected, at, options)
            have = _hold(result.time, got, at, options)
            tolerance = 0.0
            deviation = np.abs(have - want)
            bad = deviation > 0
            worst = int(np.argmax(deviation))  # the first sample with the largest deviation
        else:
            at, want = ref.time, expected
            have = (_hold if kind == "held" else _linear)(result.time, got, at, options)
            tolerance = options.abs_tol + options.range_tol * float(expected.max() - expected.min())
            deviation = np.abs(have - want)
            bad = ~(deviation <= tolerance)
            worst = int(np.argmax(deviation))
        nothing = not deviation.any()
        verdicts.append(Verdict(name, kind, tolerance, float(deviation[worst]), None if nothing else float(at[worst]),
                                float(have[worst]), float(want[worst]), int(bad.sum()), len(at), not bad.any()))
    return verdicts


def result_table(result) -> Table:
    """A `master.Result` (our runner's) as a Table."""
    return Table(result.names, result.times().copy(), result.values[: result.rows].copy(),
                 f"the run of {result.scenario.path} through the FMUs ({result.rows} rows)")


def column_mapping(pairs: list[str]) -> dict[str, str]:
    """`COLUMN=SIGNAL` texts (of --map) as {column: signal}; ValueError naming a bad one."""
    out = {}
    for pair in pairs:
        column, equals, signal = pair.partition("=")
        if not equals or not column.strip() or not signal.strip():
            raise ValueError(f"--map {pair!r}: write COLUMN=SIGNAL, e.g. --map v_i=obb.v_i")
        out[column.strip()] = signal.strip()
    return out


@dataclass(frozen=True)
class CheckReport:
    """The outcome of checking one scenario's run."""

    scenario: Path
    what: str  #: the run that was checked
    reference: Path  #: its reference trace
    samples: int  #: reference samples
    span: tuple[float, float]  #: s
    verdicts: tuple[Verdict, ...]
    error: str | None = None  #: the run stopped before it could be compared

    @property
    def passed(self) -> bool:
        return self.error is None and all(v.passed for v in self.verdicts)

    def text(self) -> str:
        """The report as `obbcpg check` prints it: a heading, one line per signal, the verdict."""
        name = self.scenario.stem
        if self.error is not None:
            return f"{name}: FAIL, the run through the FMUs stopped: {self.error}"
        failed = sum(not v.passed for v in self.verdicts)
        lines = [f"{name}: {self.what} against {self.reference} ({self.samples} samples, "
                 f"{self.span[0]:g}..{self.span[1]:g} s)"]
        lines += [f"  {verdict.line()}" for verdict in self.verdicts]
        lines.append(f"{name}: {'PASS' if not failed else 'FAIL'} ({len(self.verdicts) - failed} of "
                     f"{len(self.verdicts)} signals pass)")
        return "\n".join(lines)


def check_scenario(path: Path, result_file: Path | None = None, rename: dict[str, str] | None = None,
                   instance: str | None = None, fmus: str | None = None) -> CheckReport:
    """Check one scenario: a run through the FMUs by our master, or the CSV `result_file`
    (its columns renamed by `rename`, bare names prefixed with `instance`)."""
    path = Path(path)
    reference = Reference.of(path)
    files = Files.beside(path)
    span = (reference.options.start, reference.options.stop)
    if result_file is not None:
        result = read_table(result_file, rename or {}, instance)
        what = str(result_file)
    else:
        from ..cosim.master import CoSimulationError, run_scenario
        from ..cosim.scenario import load_scenario

        scenario = load_scenario(path, fmus=fmus)
        try:
            run = run_scenario(scenario, log=None)
        except CoSimulationError as error:
            return CheckReport(path, "the FMUs run by obbcpg", files.ref, len(reference.table.time), span, (),
                               str(error))
        result = result_table(run)
        what = f"the FMUs run by obbcpg ({scenario.algorithm})"
    verdicts = tuple(compare(reference, result))
    return CheckReport(path, what, files.ref, len(reference.table.time), span, verdicts)
