"""obbcpg: the oscillatory-building-block CPG of Yang, Rocha, Lima, Karamanoglu and França.

The library is eight packages in layers, `core` (the model maths, what an FMU carries) at
the bottom and `cli` (one module per command) at the top: docs/design.md lists them, what
each holds and may import, and every module (tests/test_layers.py reads that table).

The Python API (docs/api.md) is at the top: `obbcpg.run`, `obbcpg.check`,
`obbcpg.load_scenario`, `obbcpg.run_ssp` and the types they return, `Result`, `Scenario`, `CheckReport`,
`CoSimulationError`. They are imported at first use, so `import obbcpg` imports no numpy,
fmpy nor matplotlib.

Every Python-flavour FMU carries a copy of this file (as its bundled package's __init__):
importing it must import nothing and look nothing up (not even the version's metadata).
"""


#: The API's names, each imported from `obbcpg.api` at first use (module __getattr__).
_API = ("run", "check", "load_scenario", "run_ssp", "Result", "Scenario", "CheckReport", "CoSimulationError")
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
