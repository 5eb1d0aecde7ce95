"""Sweep throughput (called by bench/run.py): runs of the gait map (scenarios/sweeps/
gait_map.toml's axes over hexapod_wave) in plain loops, then on a LocalCluster of 1 and of 2
worker processes, with the Python FMUs and with the native FMUs. All in one call, so the
ratios compare like with like on a machine whose load changes; the rows must be the same in
every one of them (but the time columns).

- the plain loop as before (every run extracts, loads, instantiates and frees its FMUs:
  `run_one` without a pool) and as a worker runs them (one InstancePool for all runs);
- runs per second count the runs over the time from the first task handed out to the last
  row written; the cluster's start-up (processes, the FMUs sent to each worker) is reported
  beside it. The pooled plain loop runs before and after the Dask runs (its time is the
  mean), and the overhead is also given against the runs' own wall times measured on the
  worker in the same interval, which a shared machine's changing load cannot skew;
- runs per second per core: 2 workers' rate / 2.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

from obbcpg.cosim.pool import InstancePool
from obbcpg.sweep.engine import execute
from obbcpg.sweep.runner import TIME_FIELDS, header, names_for, run_one
from obbcpg.sweep.spec import load_sweep
from obbcpg.sweep.table import ResultsTable, read_rows

REPO = Path(__file__).resolve().parent.parent
#: Goals of the issue: 2 workers >= 1.8x the runs per second of 1; overhead < 10 % per run.
GOALS = {"speedup": 1.8, "overhead": 0.10}
#: The gait map's axes, fewer values for the Python FMUs (each run takes about 0.3 s).
AXES = {"python": ('["wave", "tripod"]', "[1, 2, 3, 4, 5, 6]", "[0.05, 0.1]"),
        "native": ('["wave", "medium", "tetrapod", "tripod"]', "[1, 2, 3, 4, 5, 6]",
                   "[0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25]")}
SMOKE_AXES = ('["wave"]', "[1, 2]", "[0.1, 0.2]")


class RowsDiffer(AssertionError):
    """The Dask runs did not give the plain loop's rows."""


def _sweep(folder: Path, fmus: Path, flavour: str, smoke: bool):
    text = re.sub(r'^fmu = "(\w+)"$', rf'fmu = "{fmus.resolve()}/\1.fmu"',
                  (REPO / "scenarios" / "hexapod_wave.toml").read_text(), flags=re.MULTILINE)
    if smoke:
        text = text.replace("stop = 20.0", "stop = 2.0")
    if flavour == "native":
        text = text.replace("description", 'fmus = "native"\ndescription', 1)
    (folder / f"wave_{flavour}.toml").write_text(text)
    gaits, r_flexor, periods = SMOKE_AXES if smoke else AXES[flavour]
    (folder / f"gait_map_{flavour}.toml").write_text(
        f'scenario = "wave_{flavour}.toml"\n[grid]\n"cpg.gait" = {gaits}\n"cpg.r_flexor" = {r_flexor}\n'
        f'"cpg.update_period" = {periods}\n')
    return load_sweep(folder / f"gait_map_{flavour}.toml")


def _rows(path: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in TIME_FIELDS} for row in read_rows(path)]


def measure(folder: Path, fmus: Path, smoke: bool = False, flavours=("python", "native")) -> dict:
    """flavour -> seconds of the plain loops and of 1 and 2 workers, runs per second, the ratios."""
    return {flavour: _measure(folder, fmus, flavour, smoke) for flavour in flavours}


def _measure(folder: Path, fmus: Path, flavour: str, smoke: bool) -> dict:
    sweep = _sweep(folder, fmus, flavour, smoke)
    runs = sweep.runs()
    expected = {n: [n] + sweep.cells(v) for n, v in runs}
    names = names_for(sweep)

    def plain_loop(pooled: bool, name: str) -> tuple[float, list]:
        t0 = time.perf_counter()
        with InstancePool() as pool:
            rows = [run_one(sweep, n, v, names, pool=pool if pooled else None) for n, v in runs]
        seconds = time.perf_counter() - t0
        ResultsTable(folder / f"{flavour}_{name}.csv", header(sweep), expected).append(rows)
        return seconds, rows

    fresh, fresh_rows = plain_loop(False, "fresh")
    before, pooled_rows = plain_loop(True, "pooled")
    if _rows(folder / f"{flavour}_pooled.csv") != _rows(folder / f"{flavour}_fresh.csv"):
        raise RowsDiffer(f"{flavour}: the runs on reused instances differ from the runs on fresh ones")
    out = {"runs": len(runs), "fresh": fresh,
           "fresh_setup": sum(r[-4] for r in fresh_rows) / len(runs),
           "fresh_stepping": sum(r[-3] for r in fresh_rows) / len(runs),
           "pooled_setup": sum(r[-4] for r in pooled_rows) / len(runs),
           "pooled_stepping": sum(r[-3] for r in pooled_rows) / len(runs)}
    for workers in (1, 2):
        path = folder / f"{flavour}_workers{workers}.csv"
        outcome = execute(sweep, ResultsTable(path, header(sweep), expected), workers=workers)
        if _rows(path) != _rows(folder / f"{flavour}_fresh.csv"):
            raise RowsDiffer(f"{flavour}, {workers} worker(s): the rows differ from the plain loop's")
        rows = read_rows(path)
        out[workers] = {"running": outcome.seconds - outcome.startup, "startup": outcome.startup,
                        "inside": sum(float(row["wall_time_s"]) for row in rows),
                        "setup": sum(float(row["setup_s"]) for row in rows) / len(rows),
                        "stepping": sum(float(row["stepping_s"]) for row in rows) / len(rows)}
    after, _ = plain_loop(True, "pooled_after")
    out["plain"] = (before + after) / 2  # before and after the Dask runs: the load's drift falls on both
    out["rate"] = {w: len(runs) / out[w]["running"] for w in (1, 2)}
    out["speedup"] = out["rate"][2] / out["rate"][1]
    out["overhead"] = out[1]["running"] / out["plain"] - 1
    out["outside"] = out[1]["running"] / out[1]["inside"] - 1
    return out


def report_lines(measured: dict) -> list[str]:
    """The table rows of `bench/results.md` for the sweep benchmark."""
    lines = []
    for flavour, m in measured.items():
        speed_met = "yes" if m["speedup"] >= GOALS["speedup"] else "no"
        over_met = "yes" if m["overhead"] < GOALS["overhead"] else "no"
        label = f"6. gait map, {flavour} FMUs"
        lines += [
            f"| {label}: plain loop, every run extracting and loading its FMUs (as before), {m['runs']} runs | "
            f"{m['fresh']:.2f} s = {m['runs'] / m['fresh']:.2f} runs per second (set-up {1000 * m['fresh_setup']:.1f} ms, "
            f"stepping {1000 * m['fresh_stepping']:.1f} ms per run) | | |",
            f"| {label}: plain loop, instances reused (as a worker runs them) | {m['plain']:.2f} s = "
            f"{m['runs'] / m['plain']:.2f} runs per second (set-up {1000 * m['pooled_setup']:.1f} ms, stepping "
            f"{1000 * m['pooled_stepping']:.1f} ms per run) | | |",
            f"| {label}: 1 worker process (cluster start-up {m[1]['startup']:.1f} s not counted) | "
            f"{m[1]['running']:.2f} s = {m['rate'][1]:.2f} runs per second (set-up {1000 * m[1]['setup']:.1f} ms, "
            f"stepping {1000 * m[1]['stepping']:.1f} ms per run) | | |",
            f"| {label}: 2 worker processes (start-up {m[2]['startup']:.1f} s) | {m[2]['running']:.2f} s = "
            f"{m['rate'][2]:.2f} runs per second = **{m['rate'][2] / 2:.2f} runs per second per core** | | |",
            f"| {label}: **runs per second, 2 workers / 1** (rows identical to the plain loops') | "
            f"**{m['speedup']:.2f}x** | >= {GOALS['speedup']}x | {speed_met} |",
            f"| {label}: **overhead per run, 1 worker vs the plain loop (reused)** | **{100 * m['overhead']:+.1f} %** "
            f"({1000 * (m[1]['running'] - m['plain']) / m['runs']:+.1f} ms of {1000 * m['plain'] / m['runs']:.1f} ms) | "
            f"< {100 * GOALS['overhead']:.0f} % | {over_met} |",
            f"| {label}: Dask's own share, 1 worker (running time / the runs' own wall times on the worker - 1) | "
            f"{100 * m['outside']:+.1f} % | | |",
        ]
    return lines
