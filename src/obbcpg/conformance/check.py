"""Judging a run against a scenario's reference traces, and `obbcpg check` (docs/conformance.md).

The rules, per reference signal (kinds and tolerances: conformance.crosscheck):
- the result must hold every reference signal and cover the reference span
  [StartTime, StopTime], with no sample outside it (times compared within TimeTol);
- a result's value at time t is, for discrete and held signals, its last sample at or
  before t (sample and hold); for continuous signals, its sample at t if it has one,
  else the linear interpolation between its samples on either side;
- the reference knows its value where it was recorded: at its recorded points (every
  communication point, or every record.interval of the scenario when that is coarser;
  decimation drops rows but no change) and over the communication step after each;
- discrete signals must equal the reference exactly at every reference sample and at
  every result sample where the reference knows its value (held between its samples: it
  has a row at every change it recorded), so a change at the wrong time fails even
  between reference rows;
- contact signals (0/1 foot contacts of a physics engine) are held, both the result and the
  reference, and compared at every recorded point of the reference in the span: they may
  differ at no more than a fraction CONTACT_TOL of those points;
- held and continuous signals must lie within the tube
  |result - reference| <= AbsTol + RangeTol * (max - min of the reference signal) at
  every reference sample.

A scenario with connections has a reference per coupling semantics (crosscheck.SEMANTICS);
the run is judged against each, and passes when it meets one: the report names it. When
none is met, it shows the closest (fewest failing signals, then fewest failing samples),
the first failing signal and time, and whether the run is one of the references shifted
by one communication step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .crosscheck import (CONTACT_TOL, SEMANTICS, Files, Options, Semantics, Table, made_from, read_made_from,
                         read_options, read_table, record_interval, scenario_semantics, signal_kinds)


@dataclass(frozen=True)
class Reference:
    """A scenario's reference: the samples and the .opt options."""

    table: Table
    options: Options
    kinds: dict[str, str]  #: signal -> discrete, held, continuous or contact
    #: the times (s) the reference was recorded at, rows dropped by decimation included,
    #: when coarser than every communication point; None: every communication point
    recorded: np.ndarray | None = None

    @classmethod
    def of(cls, scenario: str | Path, trace: Path | None = None) -> "Reference":
        """The reference files beside scenario file `scenario` (the trace `trace`, default
        NAME_ref.csv); ValueError naming a missing or bad one."""
        files = Files.beside(scenario)
        trace = trace or files.ref
        for needed, what in ((trace, "trace"), (files.opt, "options file")):
            if not needed.is_file():
                raise ValueError(f"{needed}: no reference {what} for {scenario}; write them with "
                                 f"`obbcpg refs --update {scenario}`")
        options = read_options(files.opt)
        table = read_table(trace)
        kinds = signal_kinds(scenario)
        unknown = [name for name in table.names if name not in kinds]
        if unknown:
            raise ValueError(f"{files.ref}: signal {unknown[0]} is no declared output of the scenario's FMUs")
        every = round(record_interval(scenario, options.step) / options.step)
        return cls(table, options, kinds, communication_points(options)[::every] if every > 1 else None)

    @property
    def every(self) -> float:
        """The interval (s) the reference was recorded at."""
        if self.recorded is None or len(self.recorded) < 2:
            return self.options.step
        return float(self.recorded[1] - self.recorded[0])

    def known(self, at: np.ndarray) -> np.ndarray:
        """Whether the reference knows its held value at each time in `at` (s): at one of its
        recorded points or within the communication step after it (outputs change only at
        communication points); everywhere when it was recorded at every one."""
        if self.recorded is None:
            return np.ones(len(at), dtype=bool)
        tol = _tolerance(at, self.options)
        index = np.clip(np.searchsorted(self.recorded, at + tol, side="right") - 1, 0, None)
        return (at + tol >= self.recorded[index]) & (at + tol < self.recorded[index] + self.options.step)

    def contact_points(self) -> np.ndarray:
        """Where contact signals are compared: every recorded point of the span (s)."""
        if self.recorded is None:
            return communication_points(self.options)
        return self.recorded[self.recorded >= self.options.start - self.options.same_time(self.options.start)]


@dataclass(frozen=True)
class Verdict:
    """How one signal compares: the worst deviation, where, and whether it is within the rules."""

    signal: str
    kind: str
    tolerance: float  #: tube half-width, 0 for discrete, the most differing points for contact
    worst: float  #: largest |result - reference|
    at: float | None  #: time (s) of the worst deviation (first one, for discrete)
    result_value: float | None
    reference_value: float | None
    failing: int  #: samples outside the rules
    samples: int  #: samples compared
    passed: bool
    first_bad: float | None = None  #: time (s) of the first sample outside the rules

    def line(self) -> str:
        rule = {"discrete": "exact", "contact": f"<= {self.tolerance:g} differ"}.get(self.kind,
                                                                               f"tube {self.tolerance:.3g}")
        head = f"{self.signal:<22} {self.kind:<10} {rule:<15} {'pass' if self.passed else 'FAIL'}"
        if self.at is None:
            return f"{head}  worst deviation 0 over {self.samples} samples"
        first = " first" if self.kind in ("discrete", "contact") else ""
        worst = (f"worst deviation {self.worst:.3g}{first} at t = {self.at:g} s (result {self.result_value:.10g}, "
                 f"reference {self.reference_value:.10g})")
        if self.passed:
            return f"{head}  {worst}"
        how = "differ" if self.kind in ("discrete", "contact") else "outside the tube"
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


def communication_points(options: Options) -> np.ndarray:
    """The communication points StartTime + n * StepSize (s) of the reference span."""
    count = round((options.stop - options.start) / options.step)
    return options.start + np.arange(count + 1) * options.step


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
        hint = ""
        if abs(t[-1] - (options.stop - options.step)) <= stop_tol and abs(t[0] - options.start) <= start_tol:
            hint = ("; if each row labelled t holds the values after the step from t (fmpy's simulate_ssp), "
                    "give --rows-after-step")
        raise ValueError(f"{result.source}: covers t = {t[0]:g}..{t[-1]:g} s; the reference spans "
                         f"{options.start:g}..{options.stop:g} s{hint}")


def compare(reference: Reference, result: Table) -> list[Verdict]:
    """One verdict per reference signal (rules: module docstring). ValueError on bad input."""
    ref, options = reference.table, reference.options
    check_span(result, options)
    missing = [name for name in ref.names if name not in result.names]
    if missing:
        columns = result.header or result.names
        raise ValueError(f"{result.source}: no column for signal {missing[0]} (columns: {', '.join(columns)}); "
                         f"rename with --map COLUMN={missing[0]} or prefix bare names with --instance")
    verdicts = []
    union = np.union1d(ref.time, result.time)
    inside = ref.time >= options.start - options.same_time(options.start)  # all, unless the span starts later
    union = union[union >= options.start - options.same_time(options.start)]
    for name in ref.names:
        kind = reference.kinds[name]
        expected, got = ref.column(name), result.column(name)
        if kind == "discrete":
            at = union[reference.known(union)]
            want = _hold(ref.time, expected, at, options)
            have = _hold(result.time, got, at, options)
            tolerance = 0.0
            deviation = np.abs(have - want)
            bad = deviation > 0
            worst = int(np.argmax(deviation))  # the first sample with the largest deviation
        elif kind == "contact":
            at = reference.contact_points()
            have, want = _hold(result.time, got, at, options), _hold(ref.time, expected, at, options)
            deviation = np.abs(have - want)
            tolerance = float(math.floor(CONTACT_TOL * len(at)))
            differing = deviation > 0
            worst = int(np.argmax(deviation))
            bad = differing if differing.sum() > tolerance else np.zeros(len(at), dtype=bool)
            verdicts.append(Verdict(name, kind, tolerance, float(deviation[worst]),
                                    float(at[worst]) if differing.any() else None, float(have[worst]),
                                    float(want[worst]), int(differing.sum()), len(at), not bad.any(),
                                    float(at[bad][0]) if bad.any() else None))
            continue
        else:
            at, want = ref.time[inside], expected[inside]
            have = (_hold if kind == "held" else _linear)(result.time, got, at, options)
            tolerance = options.abs_tol + options.range_tol * float(expected.max() - expected.min())
            deviation = np.abs(have - want)
            bad = ~(deviation <= tolerance)
            worst = int(np.argmax(deviation))
        nothing = not deviation.any()
        verdicts.append(Verdict(name, kind, tolerance, float(deviation[worst]), None if nothing else float(at[worst]),
                                float(have[worst]), float(want[worst]), int(bad.sum()), len(at), not bad.any(),
                                float(at[bad][0]) if bad.any() else None))
    return verdicts


def shifted_match(reference: Reference, result: Table, lag: float) -> bool:
    """Whether result(t + lag) equals reference(t) by the rules at every reference sample t
    for which t + lag lies in the reference span (a run `lag` s late; early when lag < 0)."""
    ref, options = reference.table, reference.options
    if any(name not in result.names for name in ref.names):
        return False
    tol = _tolerance(ref.time, options)
    keep = (ref.time + lag >= options.start - tol) & (ref.time + lag <= options.stop + tol)
    if keep.sum() < 2:
        return False
    for name in ref.names:
        kind, expected = reference.kinds[name], ref.column(name)
        have = (_linear if kind == "continuous" else _hold)(result.time, result.column(name), ref.time[keep] + lag,
                                                             options)
        tolerance = 0.0 if kind == "discrete" else options.abs_tol + options.range_tol * float(np.ptp(expected))
        if not np.all(np.abs(have - expected[keep]) <= tolerance):
            return False
    return True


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
class Attempt:
    """The run against the reference of one coupling semantics."""

    semantics: Semantics
    reference: Path
    samples: int  #: reference samples
    verdicts: tuple[Verdict, ...]
    shift: int = 0  #: +1: the run is this reference one step late, -1 one step early (checked on failure)

    @property
    def passed(self) -> bool:
        return all(v.passed for v in self.verdicts)

    @property
    def failed(self) -> int:
        return sum(not v.passed for v in self.verdicts)

    def first_failure(self) -> Verdict | None:
        """The failing signal whose first bad sample comes first."""
        failing = [v for v in self.verdicts if not v.passed]
        return min(failing, key=lambda v: v.first_bad, default=None)


@dataclass(frozen=True)
class CheckReport:
    """The outcome of checking one scenario's run against its references."""

    scenario: Path
    what: str  #: the run that was checked
    span: tuple[float, float]  #: s
    attempts: tuple[Attempt, ...]  #: the scenario's own semantics first
    error: str | None = None  #: the run stopped before it could be compared
    every: float | None = None  #: s, the references' recording interval when coarser than the step
    stale: str | None = None  #: why the references may not be of the scenario as it is (made_from differs)

    @property
    def passed(self) -> bool:
        return self.error is None and any(a.passed for a in self.attempts)

    @property
    def matched(self) -> Attempt | None:
        """The first reference the run meets."""
        return next((a for a in self.attempts if a.passed), None) if self.error is None else None

    @property
    def closest(self) -> Attempt:
        """The reference the run misses least: fewest failing signals, then fewest failing samples."""
        return min(self.attempts, key=lambda a: (a.failed, sum(v.failing for v in a.verdicts)))

    def _label(self, attempt: Attempt) -> str:
        if len(self.attempts) == 1:
            return "the reference (no connections: every coupling semantics gives the same traces)"
        return attempt.semantics.label

    def text(self, details: bool = True) -> str:
        """The report as `obbcpg check -v` prints it: a heading, one line per signal, the
        verdict (and the stale note); without `details`, the verdict (and the note) only."""
        notes = [f"{self.scenario.stem}: {self.stale}"] if self.stale else []
        if self.error is not None:
            return "\n".join([f"{self.scenario.stem}: FAIL, the run through the FMUs stopped: {self.error}", *notes])
        shown = self.matched or self.closest
        coarse = "" if self.every is None else (f"; recorded every {self.every:g} s: discrete and contact signals "
                                                 f"compared at those points only")
        lines = [f"{self.scenario.stem}: {self.what} against {shown.reference} ({shown.samples} samples, "
                 f"{self.span[0]:g}..{self.span[1]:g} s{coarse})"]
        lines += [f"  {verdict.line()}" for verdict in shown.verdicts]
        return "\n".join([*(lines if details else []), self._verdict(shown), *notes])

    def _verdict(self, shown: Attempt) -> str:
        name = self.scenario.stem
        count = f"{len(shown.verdicts) - shown.failed} of {len(shown.verdicts)} signals pass"
        if self.matched is not None:
            return f"{name}: PASS ({count}): matches {self._label(shown)}"
        first = shown.first_failure()
        verdict = f"{name}: FAIL ({count} against the closest, {self._label(shown)})"
        others = [f"{a.semantics.label}: {len(a.verdicts) - a.failed} of {len(a.verdicts)}"
                  for a in self.attempts if a is not shown]
        if others:
            verdict += f"; also tried {'; '.join(others)}"
        verdict += f"; first failing signal {first.signal} at t = {first.first_bad:g} s"
        shifted = [a for a in self.attempts if a.shift]
        if shifted:
            late = "late" if shifted[0].shift > 0 else "early"
            verdict += (f"; the run is {self._label(shifted[0])} shifted one communication step {late} "
                        f"(values passed or recorded one step off)")
        else:
            verdict += "; it is no reference shifted by one communication step"
        return verdict


def reference_traces(path: Path) -> list[tuple[Semantics, Path]]:
    """(semantics, file) of the reference traces beside scenario file `path` that exist,
    its own semantics' NAME_ref.csv first."""
    files, own = Files.beside(path), scenario_semantics(path)
    found = [(own, files.ref)]
    found += [(s, files.ref_for(s, own)) for s in SEMANTICS if s != own and files.ref_for(s, own).is_file()]
    return found


def after_step(result: Table, options: Options) -> Table:
    """A result whose row labelled t holds the values after the step from t (fmpy's
    simulate_ssp), relabelled to the end of each step; rows past StopTime dropped."""
    time = result.time + options.step
    keep = time <= options.stop + options.same_time(options.stop)
    return Table(result.names, time[keep], result.values[keep], result.source, result.header)


def judge(path: Path, result: Table, rows_after_step: bool = False) -> tuple[Attempt, ...]:
    """The run against every reference of scenario file `path`; on no match, each failed
    attempt says whether the run is that reference shifted by one step. With
    `rows_after_step`, the result is relabelled (after_step) and judged from StartTime +
    StepSize on: it holds no values for StartTime."""
    options = read_options(Files.beside(path).opt)  # one .opt for every semantics
    if rows_after_step:
        result = after_step(result, options)
        options = replace(options, start=options.start + options.step)
    attempts = []
    for semantics, trace in reference_traces(path):
        reference = replace(Reference.of(path, trace), options=options)
        attempts.append((reference, Attempt(semantics, trace, len(reference.table.time),
                                            tuple(compare(reference, result)))))
    if any(a.passed for _, a in attempts):
        return tuple(a for _, a in attempts)
    out = []
    for reference, attempt in attempts:
        step = reference.options.step
        shift = next((s for s in (1, -1) if shifted_match(reference, result, s * step)), 0)
        out.append(replace(attempt, shift=shift))
    return tuple(out)


def stale_note(path: Path) -> str | None:
    """What to do when the references beside scenario file `path` were made from another
    version of it or of its FMUs' models (their NAME_ref.digest differs from made_from);
    None when they match or the references have no digest."""
    recorded = read_made_from(Files.beside(path).digest)
    now = made_from(path)
    if recorded is None or recorded == now:
        return None
    what = "this scenario" if recorded.get("scenario") != now["scenario"] else \
        "this scenario's models (its FMUs' declarations or data files)"
    return f"the references were made from another version of {what}: obbcpg refs --update {path}"


def check_scenario(path: Path, result_file: Path | None = None, rename: dict[str, str] | None = None,
                   instance: str | None = None, rows_after_step: bool = False,
                   fmus: str | None = None, run=None, build_missing: bool = False) -> CheckReport:
    """Check one scenario: a run through the FMUs by our master (a missing model-named FMU
    built first if `build_missing`, see load_scenario), the CSV `result_file` (its columns
    renamed by `rename`, bare names prefixed with `instance`; `rows_after_step`: see `judge`),
    or `run`, a `recorder.Result` of our master already made."""
    from ..cosim.scenario import read_scenario_file

    path = Path(path)
    read_scenario_file(path)  # a missing or unreadable scenario is named before its reference
    reference = Reference.of(path)
    span = (reference.options.start, reference.options.stop)
    stale = stale_note(path)
    if result_file is not None:
        wrong = next(((column, signal) for column, signal in (rename or {}).items()
                      if signal not in reference.table.names), None)
        if wrong:
            raise ValueError(f"--map {wrong[0]}={wrong[1]}: {wrong[1]!r} is not a signal of {path} (its signals: "
                             f"{', '.join(reference.table.names)})")
        result = read_table(result_file, rename or {}, instance, keep=set(reference.table.names))
        what = str(result_file) + (" (rows relabelled to the end of their step)" if rows_after_step else "")
    else:
        from ..cosim.master import CoSimulationError, run_scenario
        from ..cosim.scenario import load_scenario

        what = "the FMUs run by obbcpg"
        if run is None:
            scenario = load_scenario(path, fmus=fmus, build_missing=build_missing)
            try:
                run = run_scenario(scenario, log=None)
            except CoSimulationError as error:
                return CheckReport(path, what, span, (), str(error), stale=stale)
        elif not run.complete:
            return CheckReport(path, what, span, (), run.error, stale=stale)
        result = result_table(run)
        what = f"{what} ({run.algorithm or run.scenario.algorithm})"
    if rows_after_step:
        span = (span[0] + reference.options.step, span[1])
    every = None if reference.recorded is None else reference.every
    return CheckReport(path, what, span, judge(path, result, rows_after_step), every=every, stale=stale)
