"""Building a SignalTable FMU for one table of values over time, e.g. a scenario's input
schedule in an SSP package (cosim.ssp), in either flavour.

The model is `fmu_src/SignalTable/` (SignalTable.py, model.c); its outputs and their table
are the fmu.toml, which `table_folder` writes from the signals, times and rows into a copy
of that folder (load_declaration then checks every entry). The copy is built like every
other FMU: the native flavour by `native.build` (the table compiled in; the binary needs
libc and libm only), the Python flavour by `fmi.build` with the fixes of every Python FMU.
pythonfmu's builder copies its own package into the FMU from wherever `pythonfmu` was
imported; in a process that has run a pythonfmu FMU, that is the FMU's extracted (and
maybe removed) copy. So the Python build runs in a fresh process: `python -m obbcpg.fmi.signal_table`.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from ..paths import FMU_SRC
from .declarations import MANIFEST, TABLE_TYPES, load_declaration

MODEL = FMU_SRC / "SignalTable"
#: The files of the model, copied beside each table's fmu.toml.
SOURCES = ("SignalTable.py", "model.c", "model_internal.h")
#: The flavours a table is built in: the Python one, the native one for FMI 2 or FMI 3.
FLAVOURS = {"python": None, "native-fmi2": 2, "native-fmi3": 3}


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value) if isinstance(value, int) else json.dumps(value)


#: (start, stop, step) in s: the run a bare `fmpy simulate` of the table makes (its DefaultExperiment).
Experiment = tuple[float, float, float]


def table_manifest(signals: list[tuple[str, str, str]], times: list[float], rows: list[list],
                   experiment: Experiment | None = None) -> str:
    """The fmu.toml of a SignalTable with outputs `signals` ((name, FMI type, description)
    each) holding `rows[i]` from `times[i]` (s, non-decreasing) until the next time, with
    `experiment` as its default experiment when given."""
    for name, kind, _ in signals:
        if kind not in TABLE_TYPES or not name.isidentifier():
            raise ValueError(f"signal table: output {name!r} of type {kind!r}: need an identifier and one of "
                             f"{', '.join(TABLE_TYPES)}")
    if any(len(row) != len(signals) for row in rows) or len(rows) != len(times):
        raise ValueError(f"signal table: need one row per time ({len(times)}) and one value per signal "
                         f"({len(signals)}) in each row")
    lines = [f"# A SignalTable of {len(signals)} outputs and {len(times)} rows (written by obbcpg.fmi.signal_table).",
             'model_name = "SignalTable"', 'kind = "signal_table"',
             f"description = {json.dumps('a table of values over time, as piecewise-constant outputs')}",
             "data = []", ""]
    if experiment is not None:
        lines += ["[default_experiment]", *(f"{key} = {_toml(float(value))}" for key, value in
                                           zip(("start", "stop", "step"), experiment)), ""]
    for k, (name, kind, description) in enumerate(signals):
        lines += ["[[variables]]", f"name = {json.dumps(name)}", 'causality = "output"', f"type = {json.dumps(kind)}",
                  f"start = {_toml(rows[0][k] if rows else 0)}",
                  f"check = {json.dumps('held' if kind == 'Real' else 'discrete')}",
                  f"description = {json.dumps(description)}", ""]
    lines += ["[table]", f"time = [{', '.join(_toml(t) for t in times)}]"]
    lines += [f"{json.dumps(name)} = [{', '.join(_toml(row[k]) for row in rows)}]"
              for k, (name, _, _) in enumerate(signals)]
    return "\n".join(lines) + "\n"


def table_folder(signals: list[tuple[str, str, str]], times: list[float], rows: list[list], folder: Path,
                 experiment: Experiment | None = None) -> Path:
    """`folder`/SignalTable: the model's sources and the table's fmu.toml (`table_manifest`),
    checked (ValueError naming the entry, e.g. `signal table: table.n[1]: ...`); its path."""
    target = folder / "SignalTable"
    target.mkdir(parents=True, exist_ok=True)
    for name in SOURCES:
        shutil.copy2(MODEL / name, target / name)
    manifest = target / MANIFEST
    manifest.write_text(table_manifest(signals, times, rows, experiment))
    try:
        load_declaration(target, data_root=target)  # every entry checked
    except ValueError as error:  # named by its entry, not by the temporary file
        raise ValueError(f"signal table: {str(error).removeprefix(str(manifest)).lstrip(': ')}") from None
    return target


def build_signal_table(signals: list[tuple[str, str, str]], times: list[float], rows: list[list], dest: Path,
                       flavour: str = "python", experiment: Experiment | None = None) -> Path:
    """Build `dest` (a .fmu path) in `flavour` (FLAVOURS): outputs `signals` holding `rows[i]`
    from `times[i]` (s) until the next time; `experiment` (start, stop, step) its default
    experiment. The native flavour raises native.build.NoCompiler without a C compiler."""
    if flavour not in FLAVOURS:
        raise ValueError(f"signal table: flavour {flavour!r}: one of {', '.join(FLAVOURS)}")
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="obbcpg_table_") as tmp:
        folder = table_folder(signals, times, rows, Path(tmp), experiment)
        if FLAVOURS[flavour] is not None:
            from .native.build import build_one

            built = build_one(folder, FLAVOURS[flavour], force=True, out_root=Path(tmp) / "native", root=folder)
            shutil.move(built.path, dest)
            return dest
        done = subprocess.run([sys.executable, "-m", __name__, str(folder), str(Path(tmp) / "out")],
                              capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"building {dest} failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
        shutil.move(Path(tmp) / "out" / "SignalTable.fmu", dest)
    return dest


def _build(folder: Path, out: Path) -> None:
    from .build import build_fmu

    build_fmu(load_declaration(folder, data_root=folder), out, repo=folder, force=True)


if __name__ == "__main__":
    _build(Path(sys.argv[1]), Path(sys.argv[2]))
