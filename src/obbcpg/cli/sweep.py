"""`obbcpg sweep SWEEP.toml`: many runs of one base on Dask (docs/sweeps.md).

Writes results/sweeps/<sweep>.csv, one row per run, appended as runs finish; running the
same sweep again computes only the runs without a row. Then draws the sweep's picture
([plot] of the sweep file) to results/sweeps/<sweep>.png. With no --scheduler a
LocalCluster of one single-threaded worker process per core runs it on this machine.
While it runs, the sweep holds its results file (lock file <file>.lock); a second sweep
on the same file is refused at once, naming the process that holds it.
Exit 0 when every run succeeded, 1 when some failed (their rows say why), when the
results file is in use or cannot be written (disk full, read-only folder); 2 bad input
(the results file of another sweep among them: it is left as it was); 130 Ctrl-C or
SIGTERM (the rows written so far are kept).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import build_dir_option, command, file_argument, output_file, require


class RunsBar:
    """Runs done, rate and time left, on one line of stderr."""

    def __init__(self, label: str, width: int = 30):
        self.label, self.width = label, width

    def __call__(self, done: int, total: int, seconds: float) -> None:
        rate = done / seconds if seconds > 0 else 0.0
        left = (total - done) / rate if rate > 0 else float("nan")
        filled = int(self.width * done / total)
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} runs  "
                         f"{rate:.1f} runs/s  {left:.0f} s left ")
        sys.stderr.flush()

    @staticmethod
    def end() -> None:
        sys.stderr.write("\n")


def _command(args: argparse.Namespace) -> int:
    require("sweep", "sweeps")
    from ..sweep.engine import execute
    from ..sweep.runner import header
    from ..sweep.spec import load_sweep
    from ..sweep.table import ResultsTable, read_rows

    sweep = load_sweep(args.sweep, fmus=args.fmus, build_missing=True)
    if sweep.plot:
        require("plot", f"the picture of [plot] in {args.sweep}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers}: give at least 1 worker")
    if args.batch is not None and args.batch < 1:
        raise ValueError(f"--batch = {args.batch}: give at least 1 run per batch")
    if args.dashboard is not None and args.scheduler is not None:
        raise ValueError("--dashboard is for the LocalCluster; a --scheduler has its own")
    out = output_file(args.out, "--out", "the results file (.csv)") or Path("results") / "sweeps" / f"{sweep.name}.csv"
    with ResultsTable(out, header(sweep), {n: [n] + sweep.cells(v) for n, v in sweep.runs()}) as table:
        bar = RunsBar(sweep.name) if sys.stderr.isatty() else None
        print(f"{sweep.name}: {sweep.description}")
        print(f"{sweep.count} runs, {len(table.done)} already in {out}")
        try:
            outcome = execute(sweep, table, scheduler=args.scheduler, workers=args.workers, batch=args.batch,
                              progress=bar, dashboard=args.dashboard)
        except KeyboardInterrupt:
            raise KeyboardInterrupt(f"interrupted; {len(table.done)} of {sweep.count} rows kept in {out} "
                                    f"(run the same command to resume)") from None
        finally:
            if bar:
                bar.end()
    if outcome.computed:
        print(f"computed {outcome.computed} runs on {outcome.workers} worker(s) in {outcome.seconds:.1f} s "
              f"({outcome.computed / outcome.seconds:.1f} runs/s); {outcome.failed} failed")
    print(f"results: {out}")
    if sweep.plot:
        from ..plot.sweep import plot_sweep

        print(f"picture: {plot_sweep(read_rows(out), sweep.plot, out.with_suffix('.png'), sweep.description)}")
    failed = sum(row["status"] == "failed" for row in read_rows(out))
    if failed:
        print(f"obbcpg sweep: {failed} of {sweep.count} runs failed; see the error column of {out}", file=sys.stderr)
        return 1
    return 0


def register(subparsers) -> None:
    from ..cosim.scenario import FLAVOURS

    p = file_argument(command(subparsers, "sweep", __doc__, _command), "sweep",
                      "sweep file (.toml), e.g. scenarios/sweeps/gait_map.toml")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                                                         "(default: a LocalCluster on this machine)")
    p.add_argument("--fmus", choices=FLAVOURS, help="which flavour of the base scenario's FMUs (as for run; default: "
                   "the scenario's fmus, else python); with native FMUs the runs step in C")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--batch", type=int, help="runs per Dask task (default: about 8 tasks per worker, at most 64 runs)")
    p.add_argument("--out", type=Path, help="results file (default results/sweeps/<sweep>.csv); a sweep holds "
                   "it (<file>.lock) while it runs, and another sweep on the same file is refused")
    p.add_argument("--dashboard", nargs="?", const=":8787", metavar="ADDRESS",
                   help="serve the LocalCluster's Dask dashboard (needs bokeh) at ADDRESS (default :8787); "
                        "off unless given")
    build_dir_option(p)
