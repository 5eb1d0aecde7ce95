"""The layers of src/obbcpg and what each may import (docs/design.md). A module's imports are
read from its source, so a forbidden import fails here even if no test runs that code."""

import ast
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]  # the checkout

PACKAGE = REPO / "src" / "obbcpg"
#: Layer -> the project's layers it may import (besides itself), bottom up.
ALLOWED = {
    "core": set(),
    "fmi": {"core"},
    "cosim": {"core", "fmi"},
    "conformance": {"core", "fmi", "cosim"},
    "analysis": {"core", "fmi", "cosim"},
    "plot": {"core", "analysis", "cosim"},
    "sweep": {"core", "fmi", "cosim", "conformance", "analysis"},
    "cli": {"core", "fmi", "cosim", "conformance", "analysis", "plot", "sweep"},
}
#: Outside packages a layer may import; the standard library is always allowed. fmi takes
#: fmpy only for the FMI headers it ships (fmi/native/build.py compiles against them); cosim
#: pandas only in Result.to_pandas (no dependency: the user's own).
EXTERNAL = {"core": {"numpy"}, "fmi": {"numpy", "pythonfmu", "fmpy"},
            "cosim": {"numpy", "fmpy", "libcosimpy", "pandas"},
            "conformance": {"numpy", "fmpy"}, "analysis": {"numpy"}, "plot": {"numpy", "matplotlib"},
            "sweep": {"numpy", "fmpy", "distributed", "dask"}, "cli": set()}
#: Modules that may import one outside package more than their layer: MuJoCo is the import of
#: the module that drives it, and of no other (the rest of core stays numpy only).
MODULE_EXTERNAL = {"core/mujoco_body.py": {"mujoco"}}


def imports(path: Path) -> list[tuple[str, int]]:
    """(absolute module, line) of every import of one source file."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    package = parts[:-1] if path.name != "__init__.py" else parts[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                found.append((".".join(base + ((node.module,) if node.module else ())), node.lineno))
            else:
                found.append((node.module, node.lineno))
    return found


def violations(layer: str) -> list[str]:
    bad = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for module, line in imports(path):
            top = module.split(".")[0]
            if top == "obbcpg":
                used = module.split(".")[1] if module.count(".") else "__init__"
                if used not in ALLOWED[layer] | {layer, "paths", "__init__"} or (layer == "core" and used == "paths"):
                    bad.append(f"{path.relative_to(REPO)}:{line} imports {module}")
            elif top not in sys.stdlib_module_names and top not in EXTERNAL[layer] | \
                    MODULE_EXTERNAL.get(str(path.relative_to(PACKAGE)), set()):
                bad.append(f"{path.relative_to(REPO)}:{line} imports {module}")
    return bad


@pytest.mark.parametrize("layer", ALLOWED)
def test_each_layer_imports_only_what_lies_below_it(layer):
    assert violations(layer) == []


def test_the_check_sees_a_forbidden_import(tmp_path, monkeypatch):
    bad = PACKAGE / "core" / "_layer_probe.py"
    bad.write_text("from ..cosim import master\nimport matplotlib\n")
    try:
        assert violations("core") == ["src/obbcpg/core/_layer_probe.py:1 imports obbcpg.cosim",
                                      "src/obbcpg/core/_layer_probe.py:2 imports matplotlib"]
    finally:
        bad.unlink()


def test_matplotlib_is_imported_only_when_a_picture_is_drawn():
    code = ("import sys, obbcpg.cli, obbcpg.analysis.segments, obbcpg.conformance.check, obbcpg.cosim.master;"
            "from obbcpg.cli import main;"
            "print('matplotlib' in sys.modules)")
    import subprocess
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr


def _module_of(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if path.name == "__init__.py" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of src/obbcpg it imports anywhere in its source (at the top, under
    TYPE_CHECKING or inside a function): `from . import x` counts as an import of module x."""
    modules = {_module_of(path): path for path in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else [])) \
                    if node.level else node.module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            edges |= {t for t in targets if t in modules and t != name}
        graph[name] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of `graph`, each as the modules around it (a strongly connected
    component of more than one module), sorted."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_import_graph_has_no_cycle():
    assert cycles(import_graph()) == []


def test_the_cycle_check_sees_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
