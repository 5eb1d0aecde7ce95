"""The limit anchor (called by bench/run.py): `cmaster.c`, a fixed-step master in C of the
bench's own, runs a scenario on the native FMUs with our master's semantics. Its plan comes
from the scenario as our master reads it (instances in stepping order, start values,
connections, schedule, recorded variables); it reports its load, stepping and write times
and writes the record rows, which must equal our master's bit for bit."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from obbcpg.cosim.adapter import PLATFORM
from obbcpg.cosim.system import Scenario
from obbcpg.fmi.native.build import compiler, fmi_headers

SOURCE = Path(__file__).with_name("cmaster.c")
ALGORITHM = {("gauss-seidel", True): "gs", ("gauss-seidel", False): "gs", ("jacobi", True): "jacobi",
             ("jacobi", False): "jacobi0"}
_CODE = {"Real": "R", "Integer": "I", "Enumeration": "I", "Boolean": "B", "String": "S"}


def build(folder: Path) -> Path | None:
    """cmaster.c compiled into `folder` (-O2, as the native FMUs), or None without a C compiler."""
    cc = compiler()
    if cc is None:
        return None
    out = folder / "cmaster"
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-D_POSIX_C_SOURCE=200809L", f"-I{fmi_headers()}",
                    str(SOURCE), "-o", str(out), "-ldl"], check=True, capture_output=True)
    return out


def _value(kind: str, value) -> str:
    if kind == "Boolean":
        return "1" if value else "0"
    if kind in ("Integer", "Enumeration"):
        return str(int(value))
    return repr(float(value)) if kind == "Real" else str(value)


def plan(scenario: Scenario, folders: dict[str, Path], algorithm: str, initial_exchange: bool, out: Path) -> str:
    """The plan of cmaster.c for `scenario` on the FMUs extracted into `folders` (instance -> folder)."""
    s = scenario
    lines, slot = [], {}
    for name in s.order:
        inst = s.instances[name]
        folder = folders[name]
        library = folder / "binaries" / PLATFORM[inst.fmi_version] / f"{inst.model_identifier}.so"
        resources = (folder / "resources").as_uri() if inst.fmi_version == 2 else f"{folder / 'resources'}/"
        lines.append(f"fmu {name} {inst.fmi_version} {library} {inst.guid} {resources}")
    for name in s.order:
        inst = s.instances[name]
        lines.append(f"init {name} {s.start!r} {s.stop!r}")
        for v, value in inst.parameters:
            lines.append(f"param {name} {_CODE[v.type]} {v.value_reference} {_value(v.type, value)}")
    needed = {c.source.path for c in s.connections} | {v.path for v in s.record}
    for name in s.order:
        for v in s.instances[name].outputs():
            if v.path in needed:
                slot[v.path] = len(slot)
                lines.append(f"out {name} {_CODE[v.type]} {v.value_reference}")
    scheduled = {v.path: v for change in s.schedule for v, _ in change.values}
    for path, v in scheduled.items():
        slot[path] = len(slot)
        lines += ["slot", f"start {slot[path]} {float(s.instances[v.instance].start_value(v))!r}"]
    for c in s.connections:
        lines.append(f"link {slot[c.source.path]} {c.target.instance} {_CODE[c.target.type]} "
                     f"{c.target.value_reference}")
    for change in s.schedule:
        for v, value in change.values:
            lines.append(f"sched {change.point} {v.instance} {_CODE[v.type]} {v.value_reference} "
                         f"{_value(v.type, value)} {slot[v.path]}")
    lines += [f"record {slot[v.path]}" for v in s.record]
    lines.append(f"run {ALGORITHM[algorithm, initial_exchange]} {s.start!r} {s.stop!r} {s.step!r} {s.steps} "
                 f"{s.record_every} {out}")
    return "\n".join(lines) + "\n"


def run(binary: Path, scenario: Scenario, algorithm: str, initial_exchange: bool) -> dict:
    """One run of the C master: its record rows, its own times -- load (dlopen, instantiate,
    initialise), stepping, write and free -- and the whole run as ours is timed: the FMUs
    extracted (in Python, as ours), the process from start to exit, the folder removed."""
    from fmpy import extract

    t0 = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="obbcpg-cmaster-"))
    try:
        folders = {}
        for name, inst in scenario.instances.items():
            folders[name] = tmp / name
            extract(str(inst.fmu), unzipdir=str(folders[name]))
        out = tmp / "rows.bin"
        done = subprocess.run([str(binary)], input=plan(scenario, folders, algorithm, initial_exchange, out),
                              capture_output=True, text=True)
        if done.returncode:
            raise RuntimeError(f"cmaster failed: {done.stderr.strip()}")
        load, stepping, write = map(float, done.stdout.split())
        rows = np.fromfile(out, dtype=np.float64).reshape(scenario.rows, len(scenario.record))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {"rows": rows, "load": load, "stepping": stepping, "write": write, "whole": time.perf_counter() - t0}
