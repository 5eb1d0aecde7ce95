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

Every Python-flavour FMU carries a copy of this file (as its bundled package's __init__):
it must import nothing and look nothing up when imported.
"""


def __getattr__(name: str):
    """`obbcpg.__version__`: the installed version, from the package metadata (pyproject.toml)."""
    if name == "__version__":
        from importlib.metadata import version

        return version("obbcpg")
    raise AttributeError(f"module 'obbcpg' has no attribute {name!r}")
