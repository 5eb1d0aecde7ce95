"""Instances kept between runs: many runs of one scenario (a sweep's worker) extract and load
each FMU once and reuse its instances.

`Master(scenario, pool=pool)` takes each instance from the pool: a kept one, reset by the
FMU's own fmi2Reset / fmi3Reset (the state right after instantiation: a native FMU clears
its model, a Python FMU makes its Python object anew), or a new one instantiated from the
FMU the pool extracted and loaded the first time (the folder and the loaded binary are
kept). The run then sets it up as a fresh one (setup experiment, start values,
initialisation). A run that ends well gives its instances back (terminate, reset); one that
fails frees them. `close()` frees every kept instance, unloads the binaries and removes the
extracted files.

A Python-flavour FMU instantiated in the same process outside the pool (a run without it)
takes over where pythonfmu 0.7.0 sends the messages of the pool's kept instances of that
FMU (observed: their messages are lost; their values are not affected). A sweep's worker
runs every run through its pool.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from .adapter import Fmi2Adapter, Fmi3Adapter, adapter_for, extract_instance, extraction_folder, safe_name
from .callbacks import LogSink, fmi2_callbacks
from .system import Instance, Scenario


class InstancePool:
    """FMUs extracted and loaded once, instances reset and reused (see the module docstring)."""

    def __init__(self):
        self.folder: Path | None = None
        self.kept: dict[tuple, list] = {}  #: (FMU file, FMI version, instance name) -> reset adapters
        self.sink: LogSink | None = None  #: the sink of the run now using the pool
        self._callbacks = None  #: FMI 2 callbacks of every instance, logging to `sink`
        self._extracted: dict[tuple[str, int], Path] = {}

    def _relay(self, instance: str, status: str, category: str, message: str) -> None:
        if self.sink is not None:
            self.sink(instance, status, category, message)

    def take(self, scenario: Scenario, name: str, sink: LogSink) -> tuple[Fmi2Adapter | Fmi3Adapter, bool]:
        """(adapter, instantiated already) of instance `name`: a kept one, or a new one not yet
        instantiated (instantiate it with `callbacks()`). ValueError for an FMU that cannot load
        (or when there is no folder to extract it under: adapter.extraction_base)."""
        self.sink = sink
        inst: Instance = scenario.instances[name]
        kept = self.kept.get(_key(inst, name))
        if kept:
            return kept.pop(), True
        if self.folder is None:
            self.folder = extraction_folder("pool")
            self._callbacks = fmi2_callbacks(self._relay)
        where = (str(inst.fmu), inst.fmi_version)
        folder = self._extracted.get(where)
        if folder is None:
            folder = self.folder / f"{len(self._extracted)}-{safe_name(inst.fmu.stem)}"
            extract_instance(scenario, name, folder)
            self._extracted[where] = folder
        return adapter_for(inst, folder, name, self._relay), False

    def callbacks(self):
        """The FMI 2 callbacks to instantiate a new instance with (its messages go to `sink`)."""
        return self._callbacks

    def give(self, inst: Instance, name: str, adapter: Fmi2Adapter | Fmi3Adapter) -> None:
        """Take back the instance of a run that ended well: terminate and reset it (freed if either
        is refused)."""
        try:
            ok = adapter.terminate() in (0, 1) and adapter.reset() in (0, 1)
        except Exception:  # noqa: BLE001 -- an instance that cannot be reset is not kept
            ok = False
        if ok:
            self.kept.setdefault(_key(inst, name), []).append(adapter)
        else:
            adapter.free()

    def close(self) -> None:
        """Free every kept instance, unload the binaries, remove the extracted FMUs. Never raises."""
        for adapters in self.kept.values():
            for adapter in adapters:
                adapter.free()
        self.kept = {}
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
        self.folder, self._extracted, self.sink = None, {}, None

    def __enter__(self) -> "InstancePool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _key(inst: Instance, name: str) -> tuple:
    return str(inst.fmu), inst.fmi_version, name
