"""Running a sweep's missing runs on Dask (`distributed`), or in a plain loop.

With no scheduler address a LocalCluster starts on this machine: one single-threaded
worker process per core, on the loopback interface, with its scratch space in a temporary
folder removed at the end, and without the dashboard unless asked for (its HTTP server
then takes a free port: no warning that 8787 is taken). The sweep, the gait names and the
bytes of the base's FMUs travel to each worker once, in a worker plugin that the
scheduler hands to every worker that joins (also one restarted after a crash); a worker
keeps the FMUs under their SHA-256 in a folder of its own in the user's private cache
(`worker_fmus`), removed when it closes, so workers need the obbcpg package but not our
files. Each worker keeps one InstancePool (cosim.pool) for the
sweep: it extracts and loads each FMU once and reuses the instances from run to run. Runs go out in batches; each batch's rows are appended to the
results table as soon as it finishes. A batch whose worker dies is rerun by Dask on
another; a batch that cannot be run gives failed rows carrying the error.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import shutil
import signal
import tempfile
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from ..core.files import replace_atomically
from ..cosim.pool import InstancePool
from ..paths import private_cache
from .runner import SEGMENT_FIELDS, TIME_FIELDS, names_for, run_batch, segment_labels
from .spec import Sweep
from .table import ResultsTable

if TYPE_CHECKING:
    from distributed import Client

#: Batches per worker the runs are cut into (when no batch size is given): enough to
#: balance the load, few enough that scheduling costs little next to the runs.
BATCHES_PER_WORKER = 8
#: Largest automatic batch (runs).
MAX_BATCH = 64
#: Seconds to wait for a cluster to start or close.
TIMEOUT = 60
#: Dask settings of a LocalCluster's workers. A worker's own threads (the statistical
#: profiler sampling the running task every 10 ms, the event loop's 20 ms tick, the system
#: and memory monitors) take the GIL from the thread that runs the co-simulations: with
#: Python FMUs, whose every call takes the GIL, they cost a one-worker sweep several per cent
#: per run. No profile, and the monitors at a slower pace.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "2s", "distributed.worker.memory.monitor-interval": "1s"}

#: Progress callback: (runs done, runs to do, seconds since the start).
Progress = Callable[[int, int, float], None]

#: Per worker process: plugin name -> (sweep, gait names, {instance: local FMU path}, instance pool).
_CONTEXT: dict[str, tuple[Sweep, dict, dict[str, Path], InstancePool]] = {}


def _plugin_class() -> type:
    """The class SweepPlugin, made at first use (module `__getattr__`, also where a worker
    unpickles it): distributed sets up its loggers when it is imported, which importing this
    module must not do."""
    from distributed import WorkerPlugin

    class SweepPlugin(WorkerPlugin):
        """Carries a sweep and its FMUs (bytes by SHA-256) to each worker, once."""

        __qualname__ = "SweepPlugin"  # pickled by reference: a worker finds it through __getattr__

        def __init__(self, name: str, sweep: Sweep, names: dict, fmus: dict[str, tuple[str, bytes]]):
            self.name, self.sweep, self.names, self.fmus = name, sweep, names, fmus
            self.folder: Path | None = None  #: this worker's copies of the FMUs (worker_fmus)

        def setup(self, worker=None) -> None:
            import fmpy.fmi2  # noqa: F401 -- what the first run would import, paid at start-up

            from ..cosim import kernel

            kernel.library()  # found (or compiled) and loaded once, at start-up rather than in the first run

            self.folder = worker_fmus(self.fmus)
            local = {instance: self.folder / f"{digest}.fmu" for instance, (digest, _) in self.fmus.items()}
            _CONTEXT[self.name] = (self.sweep, self.names, local, InstancePool())

        def teardown(self, worker=None) -> None:
            context = _CONTEXT.pop(self.name, None)
            if context is not None:
                context[3].close()
            if self.folder is not None:
                shutil.rmtree(self.folder, ignore_errors=True)

    return SweepPlugin


def __getattr__(name: str):
    if name == "SweepPlugin":
        globals()[name] = _plugin_class()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _remote_batch(plugin: str, batch: list) -> list[list[Any]]:
    sweep, names, fmus, pool = _CONTEXT[plugin]
    return run_batch(sweep, batch, names, fmus, pool)


def worker_fmus(fmus: dict[str, tuple[str, bytes]]) -> Path:
    """A new folder of this worker's in the private cache (`paths.private_cache`, sub-folder
    fmus/), holding each of `fmus` (instance -> (SHA-256, bytes)) as <SHA-256>.fmu, its bytes
    checked against the name; the plugin's teardown removes it. Nothing in it is another
    user's: the folder is made new (mkdtemp: 0700, a name no one had) in a folder only this
    user can write."""
    folder = Path(tempfile.mkdtemp(prefix=f"worker-{os.getpid()}-", dir=private_cache("fmus")))
    try:
        for digest, data in fmus.values():
            if hashlib.sha256(data).hexdigest() != digest:
                raise ValueError(f"a sweep's FMU of SHA-256 {digest} arrived with other bytes")
            path = folder / f"{digest}.fmu"
            if not path.exists():
                with replace_atomically(path, "wb") as out:
                    out.write(data)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


def fmu_payload(sweep: Sweep) -> dict[str, tuple[str, bytes]]:
    """instance -> (SHA-256, bytes) of each FMU of a scenario base."""
    if sweep.scenario is None:
        return {}
    out = {}
    for name, inst in sweep.scenario.instances.items():
        data = inst.fmu.read_bytes()
        out[name] = (hashlib.sha256(data).hexdigest(), data)
    return out


@dataclass
class Outcome:
    """What a call of `execute` did."""

    computed: int  #: runs computed now
    skipped: int  #: runs already in the table
    failed: int  #: computed runs whose status is failed
    workers: int
    seconds: float  #: wall time of the whole call
    startup: float = 0.0  #: of which starting or reaching the cluster and handing out the plugin


def _batches(todo: list, size: int) -> list[list]:
    return [todo[i: i + size] for i in range(0, len(todo), size)]


def batch_size(runs: int, workers: int) -> int:
    """The automatic batch size: runs / (BATCHES_PER_WORKER x workers), within 1..MAX_BATCH."""
    return max(1, min(MAX_BATCH, math.ceil(runs / (BATCHES_PER_WORKER * max(1, workers)))))


def _failed_rows(sweep: Sweep, batch: list, error: str) -> list[list[Any]]:
    blank = [""] * (len(SEGMENT_FIELDS) * len(segment_labels(sweep)))
    return [[n] + sweep.cells(values) + blank + [""] * len(TIME_FIELDS) + ["failed", error] for n, values in batch]


#: Seconds between two looks at a pending Ctrl-C while the cluster computes.
POLL = 0.25


@contextmanager
def _interrupts_noted():
    """Ctrl-C and SIGTERM only noted (yields a list that becomes non-empty): raised inside
    distributed's waiting they make its event loop log tracebacks."""
    noted: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return
    previous = {s: signal.signal(s, lambda signum, frame: noted.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield noted
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def _quiet_logs():
    """distributed's and tornado's loggers silent for the block."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "asyncio")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def execute(sweep: Sweep, table: ResultsTable, scheduler: str | None = None, workers: int | None = None,
            batch: int | None = None, progress: Progress | None = None,
            on_rows: Callable[[Client, list], None] | None = None, dashboard: str | None = None) -> Outcome:
    """Compute the sweep's runs that `table` lacks, on the cluster at `scheduler` or on a new
    LocalCluster of `workers` processes (default: one per core; its dashboard at the address
    `dashboard`, e.g. ":8787", else none). `on_rows(client, rows)` is called after each batch
    is written. Ctrl-C cancels what is left; the rows written stay."""
    t0 = time.perf_counter()
    runs = sweep.runs()
    todo = [(n, v) for n, v in runs if n not in table.done]
    if not todo:
        return Outcome(0, len(runs), 0, 0, 0.0)
    names = names_for(sweep)
    payload = fmu_payload(sweep)
    private_cache("fmus")  # a cache another user could write: refused here, before any worker starts
    digest = hashlib.sha256(repr((str(sweep.path), sorted((k, h) for k, (h, _) in payload.items()))).encode())
    plugin = f"obbcpg-sweep-{digest.hexdigest()[:16]}"
    import dask
    from distributed import Client, LocalCluster, wait

    cluster = scratch = None
    if scheduler is None:
        scratch = tempfile.mkdtemp(prefix="obbcpg-dask-")  # the workers' scratch space, removed at the end
        try:
            with dask.config.set(WORKER_CONFIG):  # the nannies hand the config to their workers
                cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                       processes=True, host="127.0.0.1", dashboard_address=dashboard or ":0",
                                       scheduler_kwargs={"dashboard": dashboard is not None,
                                                         "local_directory": scratch},
                                       local_directory=scratch, silence_logs=logging.ERROR)
        except BaseException:
            shutil.rmtree(scratch, ignore_errors=True)
            raise
        client = Client(cluster, timeout=TIMEOUT)
    else:
        client = Client(scheduler, timeout=TIMEOUT)
    futures = []
    failed = done = 0
    try:
        client.register_plugin(__getattr__("SweepPlugin")(plugin, sweep, names, payload), name=plugin)
        count = sum(client.nthreads().values())
        startup = time.perf_counter() - t0
        size = batch or batch_size(len(todo), count)
        futures = [client.submit(_remote_batch, plugin, b, pure=False) for b in _batches(todo, size)]
        batch_of = dict(zip((f.key for f in futures), _batches(todo, size)))
        pending = set(futures)
        with _interrupts_noted() as interrupted:
            while pending:
                if interrupted:
                    raise KeyboardInterrupt
                try:
                    finished, pending = wait(pending, timeout=POLL, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    continue
                for future in finished:
                    try:
                        rows = future.result()
                    except Exception as error:  # a batch that Dask could not run: its runs are failed rows
                        rows = _failed_rows(sweep, batch_of[future.key],
                                            " ".join(f"{type(error).__name__}: {error}".split()))
                    future.release()
                    table.append(rows)
                    done += len(rows)
                    failed += sum(row[-2] == "failed" for row in rows)
                    if progress is not None:
                        progress(done, len(todo), time.perf_counter() - t0)
                    if on_rows is not None:
                        on_rows(client, rows)
        return Outcome(done, len(runs) - len(todo), failed, count, time.perf_counter() - t0, startup)
    finally:
        with _quiet_logs():  # tearing down after Ctrl-C makes distributed log tracebacks: noise here
            client.cancel(futures)
            if cluster is None:  # a cluster of others' workers: each frees its pool and removes its FMUs now
                try:
                    client.unregister_worker_plugin(plugin)
                except Exception:  # noqa: BLE001 -- a worker gone already has nothing left to remove
                    pass
            client.close(timeout=TIMEOUT)
            if cluster is not None:
                cluster.close(timeout=TIMEOUT)
                shutil.rmtree(scratch, ignore_errors=True)


def execute_serial(sweep: Sweep, table: ResultsTable, batch: int = 1) -> Outcome:
    """The same runs in a plain loop in this process (the reference and the benchmark's baseline)."""
    t0 = time.perf_counter()
    runs = sweep.runs()
    todo = [(n, v) for n, v in runs if n not in table.done]
    names = names_for(sweep)
    failed = 0
    with InstancePool() as pool:
        for b in _batches(todo, batch):
            rows = run_batch(sweep, b, names, pool=pool)
            table.append(rows)
            failed += sum(row[-2] == "failed" for row in rows)
    return Outcome(len(todo), len(runs) - len(todo), failed, 1, time.perf_counter() - t0)
