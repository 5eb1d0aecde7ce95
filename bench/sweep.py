"""Sweep throughput (called by bench/run.py): the same runs in a plain loop, then on a
LocalCluster of 1 and of 2 worker processes. All three in one call, so the ratios compare
like with like on a machine whose load changes; the rows must be the same in all three.

Runs per second count the runs over the time from the first task handed out to the last
row written; the cluster's start-up (processes, the FMUs sent to each worker) is reported
beside it. The plain loop runs before and after the Dask runs (its time is the mean), and
the overhead is also given against the runs' own wall times measured on the worker in
the same interval, which a shared machine's changing load cannot skew.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

from obbcpg.sweep.engine import execute
from obbcpg.sweep.runner import header, names_for, run_one
from obbcpg.sweep.spec import load_sweep
from obbcpg.sweep.table import ResultsTable, read_rows

REPO = Path(__file__).resolve().parent.parent
#: Goals of the issue: 2 workers >= 1.7x the runs per second of 1; overhead < 10 % per run.
GOALS = {"speedup": 1.7, "overhead": 0.10}


class RowsDiffer(AssertionError):
    """The Dask runs did not give the plain loop's rows."""


def _sweep(folder: Path, fmus: Path, smoke: bool):
    text = re.sub(r'^fmu = "(\w+)"$', rf'fmu = "{fmus.resolve()}/\1.fmu"',
                  (REPO / "scenarios" / "hexapod_wave.toml").read_text(), flags=re.MULTILINE)
    if smoke:
        text = text.replace("stop = 20.0", "stop = 2.0")
    (folder / "wave.toml").write_text(text)
    grid = "[1, 2]" if smoke else "[1, 2, 3, 4, 5, 6]"
    periods = "[0.1, 0.2]" if smoke else "[0.05, 0.1, 0.15, 0.2]"
    (folder / "bench_sweep.toml").write_text(f'scenario = "wave.toml"\n[grid]\n"cpg.r_flexor" = {grid}\n'
                                             f'"cpg.update_period" = {periods}\n')
    return load_sweep(folder / "bench_sweep.toml")


def _rows(path: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in read_rows(path)]


def measure(folder: Path, fmus: Path, smoke: bool = False) -> dict:
    """Seconds of the plain loop and of 1 and 2 workers, their runs per second and the ratios."""
    sweep = _sweep(folder, fmus, smoke)
    runs = sweep.runs()
    expected = {n: [n] + sweep.cells(v) for n, v in runs}
    names = names_for(sweep)

    def plain_loop() -> tuple[float, list]:
        t0 = time.perf_counter()
        rows = [run_one(sweep, n, v, names) for n, v in runs]
        return time.perf_counter() - t0, rows

    before, plain_rows = plain_loop()
    ResultsTable(folder / "plain.csv", header(sweep), expected).append(plain_rows)
    out = {"runs": len(runs)}
    for workers in (1, 2):
        path = folder / f"workers{workers}.csv"
        outcome = execute(sweep, ResultsTable(path, header(sweep), expected), workers=workers)
        if _rows(path) != _rows(folder / "plain.csv"):
            raise RowsDiffer(f"{workers} worker(s): the rows differ from the plain loop's")
        inside = sum(float(row["wall_time_s"]) for row in read_rows(path))
        out[workers] = {"running": outcome.seconds - outcome.startup, "startup": outcome.startup, "inside": inside}
    after, _ = plain_loop()
    out["plain"] = (before + after) / 2  # before and after the Dask runs: the load's drift falls on both
    out["rate"] = {w: len(runs) / out[w]["running"] for w in (1, 2)}
    out["speedup"] = out["rate"][2] / out["rate"][1]
    out["overhead"] = out[1]["running"] / out["plain"] - 1
    out["outside"] = out[1]["running"] / out[1]["inside"] - 1
    return out


def report_lines(m: dict) -> list[str]:
    """The table rows of `bench/results.md` for the sweep benchmark."""
    speed_met = "yes" if m["speedup"] >= GOALS["speedup"] else "no"
    over_met = "yes" if m["overhead"] < GOALS["overhead"] else "no"
    return [
        f"| 6. sweep: plain loop over {m['runs']} co-simulations (hexapod_wave, r_flexor x update_period) | "
        f"{m['plain']:.2f} s = {m['runs'] / m['plain']:.2f} runs per second | | |",
        f"| 6. sweep on 1 worker process (cluster start-up {m[1]['startup']:.1f} s not counted) | "
        f"{m[1]['running']:.2f} s = {m['rate'][1]:.2f} runs per second | | |",
        f"| 6. sweep on 2 worker processes (start-up {m[2]['startup']:.1f} s) | {m[2]['running']:.2f} s = "
        f"{m['rate'][2]:.2f} runs per second | | |",
        f"| 6. **runs per second, 2 workers / 1** (rows identical to the plain loop's) | **{m['speedup']:.2f}x** | "
        f">= {GOALS['speedup']}x | {speed_met} |",
        f"| 6. **overhead per run, 1 worker vs the plain loop** | **{100 * m['overhead']:+.1f} %** "
        f"({1000 * (m[1]['running'] - m['plain']) / m['runs']:+.1f} ms of {1000 * m['plain'] / m['runs']:.0f} ms) | "
        f"< {100 * GOALS['overhead']:.0f} % | {over_met} |",
        f"| 6. Dask's own share, 1 worker (running time / the runs' own wall times on the worker - 1, same interval) | "
        f"{100 * m['outside']:+.1f} % | | |",
    ]
