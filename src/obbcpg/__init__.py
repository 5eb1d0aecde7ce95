"""obbcpg: the oscillatory-building-block CPG of Yang, Rocha, Lima, Karamanoglu and França.

Layers, each importing only those listed before it (docs/design.md):
- `core`: the model maths -- OBB parameters, exact and float arithmetic, networks and
  presets, SMER dynamics, the leg model and its static stability, the update-time rule. Standard library and
  numpy only; this is what an FMU carries.
- `fmi`: FMU variable declarations, the version-neutral slave, the FMI 2 binding to
  pythonfmu, the generic network CPG, the FMU builder, the SignalTable FMU builder.
- `cosim`: scenarios, the co-simulation master, recording, input schedules, SSP export,
  libcosim as a second master, run reports.
- `conformance`: Cross-Check files, the independent reference generator (one trace per
  coupling semantics), the per-FMU Cross-Check sets, the checker.
- `analysis`: gait metrics, the SMER link, walking, a run replayed for the animation, the
  comparison with the paper.
- `sweep`: sweep files, one run's row, the resumable results table, Dask execution.
- `plot`: pictures and the animation (matplotlib, imported only when a picture is drawn).
- `cli`: one module per command.

The Python API (docs/api.md) is at the top: `obbcpg.run`, `obbcpg.check`,
`obbcpg.load_scenario` and the types they return, `Result`, `Scenario`, `CheckReport`,
`CoSimulationError`. They are imported at first use, so `import obbcpg` imports no numpy,
fmpy nor matplotlib.

Every Python-flavour FMU carries a copy of this file (as its bundled package's __init__):
importing it must import nothing and look nothing up (not even the version's metadata).
"""


#: The API's names, each imported from `obbcpg.api` at first use (module __getattr__).
_API = ("run", "check", "load_scenario", "Result", "Scenario", "CheckReport", "CoSimulationError")
__all__ = ["__version__", *_API]


def __getattr__(name: str):
    """The API's names from `obbcpg.api`, and `__version__`: the installed version, from the
    package metadata (pyproject.toml)."""
    if name == "__version__":
        from importlib.metadata import version

        return version("obbcpg")
    if name in _API:
        from . import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'obbcpg' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | {"__version__", *_API})
