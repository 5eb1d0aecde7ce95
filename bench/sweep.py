"""Sweep throughput (called by bench/run.py): runs of the gait map (scenarios/sweeps/
gait_map.toml's axes over hexapod_wave) in plain loops, on a LocalCluster of 1 and of 2
worker processes, and on 1 and 2 bare processes, with the Python FMUs and with the native
FMUs. Repeated, each repeat running all of them one after the other, so the ratios of one
repeat compare like with like on a machine whose load changes; medians of the per-repeat
ratios are reported. The rows must be the same in every one of them (but the time columns).

- the plain loop as before (every run extracts, loads, instantiates and frees its FMUs:
  `run_one` without a pool; first repeat only) and as a worker runs them (one InstancePool
  for all runs), before and after the Dask runs (its time is the mean);
- runs per second count the runs over the time from the first task handed out to the last
  row written; the cluster's start-up (processes, the FMUs sent to each worker) is reported
  beside it. The overhead is also given against the runs' own wall times measured on the
  worker in the same interval, which a shared machine's changing load cannot skew;
- bare processes: the same runs split in two by run number over two spawned Python
  processes with nothing else in them (each with its own InstancePool, started and
  imported before the clock starts): what two processes on this machine can do at all,
  the ceiling of any scheduler's 2 workers / 1;
- runs per second per core: 2 workers' rate / 2.
"""

from __future__ import annotations

import multiprocessing
import re
import statistics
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


def _bare_process(sweep, names, share, ready, go, results) -> None:
    """One bare process: say it is ready, wait for the start, run its share of the runs, send the rows."""
    ready.send(True)
    go.wait()
    with InstancePool() as pool:
        rows = [run_one(sweep, n, v, names, pool=pool) for n, v in share]
    results.send(rows)


def bare_processes(sweep, names, runs: list, processes: int) -> tuple[float, list]:
    """(seconds from the start signal to the last rows received, the rows by run number) of
    `processes` spawned processes, process i running runs i, i + processes, ..."""
    context = multiprocessing.get_context("spawn")
    go = context.Event()
    children, readies, results = [], [], []
    for i in range(processes):
        ready_out, ready_in = context.Pipe(duplex=False)
        result_out, result_in = context.Pipe(duplex=False)
        child = context.Process(target=_bare_process, args=(sweep, names, runs[i::processes], ready_in, go, result_in))
        child.start()
        children.append(child)
        readies.append(ready_out)
        results.append(result_out)
    try:
        for ready in readies:
            ready.recv()
        t0 = time.perf_counter()
        go.set()
        rows = [row for result in results for row in result.recv()]
        seconds = time.perf_counter() - t0
    finally:
        for child in children:
            child.join(timeout=60)
            if child.is_alive():
                child.kill()
    return seconds, sorted(rows, key=lambda row: row[0])


def measure(folder: Path, fmus: Path, smoke: bool = False, flavours=("python", "native"), repeats: int = 3) -> dict:
    """flavour -> per repeat: seconds of the plain loops, of 1 and 2 workers and of 1 and 2 bare
    processes; and the medians of the per-repeat rates and ratios."""
    return {flavour: _measure(folder, fmus, flavour, smoke, repeats) for flavour in flavours}


def _measure(folder: Path, fmus: Path, flavour: str, smoke: bool, repeats: int) -> dict:
    sweep = _sweep(folder, fmus, flavour, smoke)
    runs = sweep.runs()
    expected = {n: [n] + sweep.cells(v) for n, v in runs}
    names = names_for(sweep)
    without_times = [i for i, name in enumerate(header(sweep)) if name not in TIME_FIELDS]

    def plain_loop(pooled: bool, name: str) -> tuple[float, list]:
        t0 = time.perf_counter()
        with InstancePool() as pool:
            rows = [run_one(sweep, n, v, names, pool=pool if pooled else None) for n, v in runs]
        seconds = time.perf_counter() - t0
        ResultsTable(folder / f"{flavour}_{name}.csv", header(sweep), expected).append(rows)
        return seconds, rows

    fresh, fresh_rows = plain_loop(False, "fresh")
    reference = _rows(folder / f"{flavour}_fresh.csv")
    out = {"runs": len(runs), "fresh": fresh,
           "fresh_setup": sum(r[-4] for r in fresh_rows) / len(runs),
           "fresh_stepping": sum(r[-3] for r in fresh_rows) / len(runs), "repeats": []}
    for repeat in range(repeats):
        m: dict = {}
        before, pooled_rows = plain_loop(True, f"pooled{repeat}")
        if _rows(folder / f"{flavour}_pooled{repeat}.csv") != reference:
            raise RowsDiffer(f"{flavour}: the runs on reused instances differ from the runs on fresh ones")
        m["pooled_setup"] = sum(r[-4] for r in pooled_rows) / len(runs)
        m["pooled_stepping"] = sum(r[-3] for r in pooled_rows) / len(runs)
        for workers in (1, 2):
            path = folder / f"{flavour}_workers{workers}_{repeat}.csv"
            outcome = execute(sweep, ResultsTable(path, header(sweep), expected), workers=workers)
            if _rows(path) != reference:
                raise RowsDiffer(f"{flavour}, {workers} worker(s): the rows differ from the plain loop's")
            rows = read_rows(path)
            m[workers] = {"running": outcome.seconds - outcome.startup, "startup": outcome.startup,
                          "inside": sum(float(row["wall_time_s"]) for row in rows),
                          "setup": sum(float(row["setup_s"]) for row in rows) / len(rows),
                          "stepping": sum(float(row["stepping_s"]) for row in rows) / len(rows)}
        for processes in (1, 2):
            seconds, rows = bare_processes(sweep, names, runs, processes)
            if [[row[i] for i in without_times] for row in rows] != \
                    [[row[i] for i in without_times] for row in fresh_rows]:
                raise RowsDiffer(f"{flavour}, {processes} bare process(es): the rows differ from the plain loop's")
            m[f"bare{processes}"] = seconds
        after, _ = plain_loop(True, f"pooled_after{repeat}")
        m["plain"] = (before + after) / 2  # before and after the other runs: the load's drift falls on both
        m["rate"] = {w: len(runs) / m[w]["running"] for w in (1, 2)}
        m["speedup"] = m["rate"][2] / m["rate"][1]
        m["bare_speedup"] = m["bare1"] / m["bare2"]
        m["overhead"] = m[1]["running"] / m["plain"] - 1
        m["bare_overhead"] = m[1]["running"] / m["bare1"] - 1
        m["outside"] = m[1]["running"] / m[1]["inside"] - 1
        out["repeats"].append(m)
    return out


def _spread(values: list[float]) -> tuple[float, float, float]:
    return statistics.median(values), min(values), max(values)


def report_lines(measured: dict) -> list[str]:
    """The table rows of `bench/results.md` for the sweep benchmark: medians over the repeats
    [min - max], each ratio taken within a repeat."""
    lines = []
    for flavour, m in measured.items():
        reps, runs = m["repeats"], m["runs"]

        def med(key, inner=None):
            return _spread([r[key] if inner is None else r[key][inner] for r in reps])

        def per_run(seconds: float) -> str:
            return f"{1000 * seconds / runs:.1f} ms"

        speed, bare_speed, over, bare_over, outside = (_spread([r[k] for r in reps]) for k in
                                                       ("speedup", "bare_speedup", "overhead", "bare_overhead",
                                                        "outside"))
        plain, one, two = med("plain"), med(1, "running"), med(2, "running")
        rate1, rate2 = med("rate", 1), med("rate", 2)
        bare1, bare2 = med("bare1"), med("bare2")
        label = f"6. gait map, {flavour} FMUs"
        n = len(reps)
        lines += [
            f"| {label}: plain loop, every run extracting and loading its FMUs (as before), {runs} runs, once | "
            f"{m['fresh']:.2f} s = {runs / m['fresh']:.2f} runs per second (set-up {1000 * m['fresh_setup']:.1f} ms, "
            f"stepping {1000 * m['fresh_stepping']:.1f} ms per run) | | |",
            f"| {label}: plain loop, instances reused (as a worker runs them), median of {n} | {plain[0]:.2f} s "
            f"[{plain[1]:.2f} - {plain[2]:.2f}] = {runs / plain[0]:.2f} runs per second (set-up "
            f"{1000 * med('pooled_setup')[0]:.1f} ms, stepping {1000 * med('pooled_stepping')[0]:.1f} ms per run) | | |",
            f"| {label}: 1 worker process (cluster start-up {med(1, 'startup')[0]:.1f} s not counted) | "
            f"{one[0]:.2f} s [{one[1]:.2f} - {one[2]:.2f}] = {rate1[0]:.2f} runs per second (set-up "
            f"{1000 * _spread([r[1]['setup'] for r in reps])[0]:.1f} ms, stepping "
            f"{1000 * _spread([r[1]['stepping'] for r in reps])[0]:.1f} ms per run) | | |",
            f"| {label}: 2 worker processes (start-up {med(2, 'startup')[0]:.1f} s) | {two[0]:.2f} s "
            f"[{two[1]:.2f} - {two[2]:.2f}] = {rate2[0]:.2f} runs per second = "
            f"**{rate2[0] / 2:.2f} runs per second per core** | | |",
            f"| {label}: **runs per second, 2 workers / 1** (rows identical to the plain loops') | "
            f"**{speed[0]:.2f}x** ({speed[1]:.2f} - {speed[2]:.2f}) | >= {GOALS['speedup']}x | "
            f"{'yes' if speed[0] >= GOALS['speedup'] else 'no'} |",
            f"| {label}: 2 bare processes / 1, no Dask (the machine's ceiling; {bare1[0]:.2f} s and {bare2[0]:.2f} s) | "
            f"{bare_speed[0]:.2f}x ({bare_speed[1]:.2f} - {bare_speed[2]:.2f}) | | |",
            f"| {label}: **overhead per run, 1 worker vs the plain loop (reused)** | **{100 * over[0]:+.1f} %** "
            f"({100 * over[1]:+.1f} - {100 * over[2]:+.1f}; {per_run(one[0])} against {per_run(plain[0])}) | "
            f"< {100 * GOALS['overhead']:.0f} % | {'yes' if over[0] < GOALS['overhead'] else 'no'} |",
            f"| {label}: overhead per run, 1 worker vs 1 bare process (Dask's part of it) | "
            f"{100 * bare_over[0]:+.1f} % ({100 * bare_over[1]:+.1f} - {100 * bare_over[2]:+.1f}) | | |",
            f"| {label}: Dask's own share, 1 worker (running time / the runs' own wall times on the worker - 1) | "
            f"{100 * outside[0]:+.1f} % | | |",
        ]
    return lines
