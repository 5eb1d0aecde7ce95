"""Importing the library changes nothing global: a user's matplotlib backend and logging set-up
are theirs (a notebook's inline plots keep working), and `import obbcpg` stays cheap."""

import json
import pkgutil
import subprocess
import sys

import obbcpg

#: Modules that run something when imported (the command line's entry point).
RUN_AT_IMPORT = {"obbcpg.cli.__main__", "obbcpg.__main__"}


def library_modules() -> list[str]:
    names = [m.name for m in pkgutil.walk_packages(obbcpg.__path__, "obbcpg.")]
    return sorted(n for n in names if n not in RUN_AT_IMPORT)


#: Runs in a fresh interpreter: the state before and after importing the modules given.
PROBE = """
import importlib, json, logging, sys
import matplotlib
matplotlib.use("svg")          # the user's choice, made before importing the library
def state():
    loggers = {name: (type(l).__name__, l.level, len(l.handlers), getattr(l, "propagate", None), l.disabled if
               hasattr(l, "disabled") else None) for name, l in logging.Logger.manager.loggerDict.items()
               if isinstance(l, logging.Logger)}
    root = logging.getLogger()
    return {"backend": matplotlib.get_backend(), "root": [root.level, [type(h).__name__ for h in root.handlers]],
            "disabled": logging.root.manager.disable, "loggers": loggers}
before = state()
for name in sys.argv[1:]:
    importlib.import_module(name)
after = state()
changed = {name: [before["loggers"].get(name), value] for name, value in after["loggers"].items()
           if name in before["loggers"] and before["loggers"][name] != value
           or name not in before["loggers"] and (value[1] != 0 or value[2] or value[3] is False or value[4])}
print(json.dumps({"backend": [before["backend"], after["backend"]], "root": [before["root"], after["root"]],
                  "disabled": [before["disabled"], after["disabled"]], "changed_loggers": changed}))
"""


def probe(modules: list[str]) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, *modules], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_importing_every_library_module_leaves_the_backend_and_logging_alone():
    modules = library_modules()
    assert "obbcpg.plot.run" in modules and "obbcpg.sweep.engine" in modules and len(modules) > 60
    seen = probe(modules)
    assert seen["backend"] == ["svg", "svg"]
    assert seen["root"][0] == seen["root"][1]
    assert seen["disabled"] == [0, 0]
    assert seen["changed_loggers"] == {}


def test_the_probe_sees_a_module_that_sets_the_backend_or_configures_logging():
    # matplotlib.use and logging set-up done between the two looks, as a library module must not.
    code = "import matplotlib, logging; matplotlib.use('Agg'); logging.basicConfig(); logging.getLogger('x').setLevel(5)"
    done = subprocess.run([sys.executable, "-c", PROBE.replace("before = state()", f"before = state()\n{code}")],
                          capture_output=True, text=True)
    seen = json.loads(done.stdout)
    assert seen["backend"] == ["svg", "Agg"]
    assert seen["root"][0] != seen["root"][1]
    assert list(seen["changed_loggers"]) == ["x"]
