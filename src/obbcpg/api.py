"""The Python API, what `import obbcpg` offers (docs/api.md): load a scenario, run it, check a run.

    import obbcpg
    result = obbcpg.run("scenarios/hexapod_wave.toml", fmus="native")
    result.times(), result.column("legs.body_velocity")     # s, m/s
    report = obbcpg.check("scenarios/hexapod_wave.toml", result=result)
    report.passed, report.text()

These four names (and `run_ssp`, which runs an exported SSP package in fmpy), `Result`,
`Scenario`, `CheckReport` and `CoSimulationError` are the stable surface; the modules below them (`obbcpg.cosim`, `obbcpg.conformance`, ...) may
change between versions.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from typing import Callable

from .conformance.check import CheckReport, check_scenario
from .cosim.callbacks import LogSink, print_log
from .cosim.master import CoSimulationError, run_scenario
from .cosim.recorder import Result
from .cosim.scenario import load_scenario as _load_scenario
from .cosim.system import Scenario

__all__ = ["run", "check", "load_scenario", "run_ssp", "Result", "Scenario", "CheckReport", "CoSimulationError"]


def load_scenario(source: str | Path | dict, fmus: str | None = None, *, base: str | Path | None = None,
                  name: str = "scenario") -> Scenario:
    """Read and check a scenario file or dict (`cosim.scenario.load_scenario`, whose docstring
    says more); an FMU named by model that is not built yet is built first. No FMU is instantiated.
    Its warnings (an input nothing drives) name the line that called the API."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scenario = _load_scenario(source, fmus, base=base, name=name, build_missing=True)
    frame, level = sys._getframe(), 1
    while frame.f_back is not None and frame.f_globals.get("__name__") == __name__:  # out of this module
        frame, level = frame.f_back, level + 1
    for caught_warning in caught:
        warnings.warn(caught_warning.message, caught_warning.category, stacklevel=level)
    return scenario


def _scenario(scenario: str | Path | dict | Scenario, fmus: str | None, base, name) -> Scenario:
    if isinstance(scenario, Scenario):
        if fmus is not None or base is not None:
            raise ValueError(f"{scenario.path}: fmus= and base= apply when loading; give them to load_scenario")
        return scenario
    return load_scenario(scenario, fmus, base=base, name=name)


def run(scenario: str | Path | dict | Scenario, fmus: str | None = None, *, algorithm: str | None = None,
        initial_exchange: bool | None = None, log: LogSink | None = print_log,
        progress: Callable[[float], None] | None = None, base: str | Path | None = None,
        name: str = "scenario") -> Result:
    """Co-simulate a scenario with obbcpg's master and return what it recorded.

    `scenario`: a scenario file (.toml), a dict of the same tables (relative FMU paths
    relative to `base`, default the current directory; called `name`), or a `Scenario`
    from `load_scenario`. `fmus`: the flavour of its FMUs (python, native, native-fmi2,
    native-fmi3; default the scenario's `fmus`, else python). `algorithm` (gauss-seidel,
    jacobi) and `initial_exchange` override the scenario's [experiment]. FMU messages go
    to `log(instance, status, category, message)` (default: stderr; None keeps them only in
    `Result.messages`); `progress(fraction)` is called about a hundred times.

    Writes no file (`Result.write_csv` does). Raises ValueError (one line) on a bad
    scenario, CoSimulationError when an FMU refuses a step: its `result` holds the rows
    up to the failure.
    """
    return run_scenario(_scenario(scenario, fmus, base, name), algorithm, initial_exchange, log, progress)


def check(scenario: str | Path | Scenario, result: Result | str | Path | None = None, fmus: str | None = None, *,
          rename: dict[str, str] | None = None, instance: str | None = None,
          rows_after_step: bool = False) -> CheckReport:
    """Compare a run with the scenario's reference traces, as `obbcpg check` does
    (docs/conformance.md); return the report (`passed`, `matched`, `text()`).

    `scenario`: a scenario file, or a `Scenario` loaded from one (the references are the
    files beside it, written by `obbcpg refs --update FILE`). `result`: a `Result` of
    `run`; a CSV file another tool wrote (`rename` maps its column names to signals,
    `instance` prefixes bare names, `rows_after_step` as `check --rows-after-step`); or
    None to run the scenario's FMUs of flavour `fmus` now. Raises ValueError (one line)
    when the scenario, its references or the CSV are missing or bad.
    """
    from_dict = ("a scenario made from a dict has no reference traces: write it to a file, then "
                 "`obbcpg refs --update FILE`")
    if isinstance(scenario, dict):
        raise ValueError(f"scenario = a dict: {from_dict}")
    if not isinstance(scenario, (str, Path, Scenario)):
        raise ValueError(f"scenario = {scenario!r}: give a scenario file or a Scenario loaded from one")
    path = scenario.path if isinstance(scenario, Scenario) else Path(scenario)
    if not path.is_file():
        raise ValueError(f"{path}: {from_dict if isinstance(scenario, Scenario) else 'no such scenario file'}")
    csv = None
    if isinstance(result, (str, Path)):
        csv, result = Path(result), None
    elif result is not None and not isinstance(result, Result):
        raise ValueError(f"result = {result!r}: give a Result of obbcpg.run, a CSV file, or None")
    if result is not None and fmus is not None:
        raise ValueError(f"fmus = {fmus!r}: the result is already run; give fmus only to run the FMUs now")
    if csv is None and (rename or instance or rows_after_step):
        raise ValueError("rename, instance and rows_after_step describe a CSV result; give result=FILE")
    return check_scenario(path, csv, rename, instance, rows_after_step, fmus, result, build_missing=True)


def run_ssp(scenario: str | Path | Scenario, ssp: str | Path, fmus: str | None = None):
    """Run the SSP package `ssp` that `obbcpg export-ssp` wrote of `scenario` with fmpy's SSP
    master, `fmpy.ssp.simulation.simulate_ssp` (fixed-step Jacobi without the initial
    exchange), over the scenario's span and step and with its start values: fmpy reads
    neither the package's DefaultExperiment nor its ParameterBindings, so a bare
    `simulate_ssp(ssp)` runs 0..1 s from the FMUs' own start values.

    Returns fmpy's rows (a numpy structured array), one per communication step: `time`, the
    start of the step (s), and `component.connector`, the values after it;
    `fmpy.util.write_csv(FILE, rows)` writes them and `obbcpg check SCENARIO --result FILE
    --rows-after-step` judges them. `fmus`: the flavour to load the scenario with (its
    variables' types; the package holds its own FMUs). ValueError (one line) for a String
    start value, which fmpy's master cannot set.
    """
    from .cosim.ssp import simulate_exported

    if not Path(ssp).is_file():
        raise ValueError(f"{ssp}: no such SSP package; write it with `obbcpg export-ssp SCENARIO --out {ssp}`")
    return simulate_exported(_scenario(scenario, fmus, None, "scenario"), ssp)
