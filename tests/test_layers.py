"""The layers of src/obbcpg and what each may import, as docs/design.md's table lists them (the
one list: this test reads it). A module's imports and the subprocesses it starts are read from
its source, so a forbidden one fails here even if no test runs that code."""

import ast
import re
import sys
from pathlib import Path

import pytest

from conftest import REPO

PACKAGE = REPO / "src" / "obbcpg"
DESIGN = REPO / "docs" / "design.md"
LAYER_HEADER = ("package", "holds", "imports of the project", "imports from outside")
MODULE_HEADER = ("module", "holds")
#: The calls that start a process: subprocess's, os's exec/spawn/system family, asyncio's.
RUNNERS = {"subprocess": {"run", "Popen", "call", "check_call", "check_output", "getoutput", "getstatusoutput"},
           "os": {"system", "popen", "posix_spawn", "posix_spawnp", *(f"exec{s}" for s in
                  ("l", "le", "lp", "lpe", "v", "ve", "vp", "vpe")), *(f"spawn{s}" for s in
                  ("l", "le", "lp", "lpe", "v", "ve", "vp", "vpe"))},
           "asyncio": {"create_subprocess_exec", "create_subprocess_shell"}}


def design_tables(header: tuple[str, ...]) -> list[tuple[str, ...]]:
    """The rows of docs/design.md's table with this header, each cell stripped."""
    lines = DESIGN.read_text().splitlines()
    cells = [tuple(c.strip() for c in line.strip().split("|")[1:-1]) for line in lines]
    start = cells.index(header) + 2
    end = next((k for k in range(start, len(lines)) if not lines[k].startswith("|")), len(lines))
    return cells[start:end]


def _names(cell: str) -> list[str]:
    return re.findall(r"`(\w+)`", cell)


def layers() -> tuple[dict[str, set[str]], dict[str, set[str]], dict[str, set[str]]]:
    """From design.md's table, bottom up: layer -> the layers it may import; layer -> the
    outside packages it may import; module (`core/mujoco_body.py`) -> the outside packages
    it may import besides its layer's (written "`mujoco` in `mujoco_body` only")."""
    allowed, external, module_external = {}, {}, {}
    for package, _, project, outside in design_tables(LAYER_HEADER):
        layer = package.strip("`")
        allowed[layer] = set(_names(project))
        for name, module in re.findall(r"`(\w+)` in `(\w+)`", outside):
            module_external.setdefault(f"{layer}/{module}.py", set()).add(name)
        external[layer] = set(_names(re.sub(r"`\w+` in `\w+`", "", outside)))
    return allowed, external, module_external


ALLOWED, EXTERNAL, MODULE_EXTERNAL = layers()


def imports(path: Path) -> list[tuple[str, int]]:
    """(absolute module, line) of every import of one source file."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    package = parts[:-1]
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


def _started(text: str) -> list[str]:
    """The obbcpg modules a command-line string starts: `obbcpg.<module>` (python -m), or
    `obbcpg` (the command, or python -m obbcpg: the cli)."""
    found = []
    for word in text.split():
        if word == "obbcpg":
            found.append("obbcpg.cli")
        elif re.fullmatch(r"obbcpg(\.\w+)+", word):
            found.append("obbcpg.cli" if word == "obbcpg.__main__" else word)
    return found


def subprocesses(path: Path) -> list[tuple[str, int]]:
    """(obbcpg module, line) of every obbcpg module a source file starts in a process: the
    string constants of a subprocess/os/asyncio call's arguments, and of every assignment to
    a name among them (`command = [...]; subprocess.run(command)`)."""
    tree = ast.parse(path.read_text())
    runners = {(module, name) for module, names in RUNNERS.items() for name in names}
    direct = {alias.asname or alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
              and node.module in RUNNERS for alias in node.names if alias.name in RUNNERS[node.module]}
    assigned: dict[str, list[ast.AST]] = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)) and node.value is not None:
            for target in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                if isinstance(target, ast.Name):
                    assigned.setdefault(target.id, []).append(node.value)
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if not ((isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and (f.value.id, f.attr) in runners)
                or (isinstance(f, ast.Name) and f.id in direct)):
            continue
        todo, seen = [*node.args, *(k.value for k in node.keywords)], set()
        while todo:
            for sub in ast.walk(todo.pop()):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                    found += [(module, node.lineno) for module in _started(sub.value)]
                elif isinstance(sub, ast.Name) and sub.id not in seen:
                    seen.add(sub.id)
                    todo += assigned.get(sub.id, [])
    return found


def _forbidden(layer: str, module: str) -> bool:
    used = module.split(".")[1] if module.count(".") else "__init__"
    return used not in ALLOWED[layer] | {layer, "paths", "__init__"} or (layer == "core" and used == "paths")


def violations(layer: str) -> list[str]:
    bad = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        where = path.relative_to(REPO)
        for module, line in imports(path):
            top = module.split(".")[0]
            if top == "obbcpg":
                if _forbidden(layer, module):
                    bad.append(f"{where}:{line} imports {module}")
            elif top not in sys.stdlib_module_names and top not in EXTERNAL[layer] | \
                    MODULE_EXTERNAL.get(str(path.relative_to(PACKAGE)), set()):
                bad.append(f"{where}:{line} imports {module}")
        bad += [f"{where}:{line} starts {module} in a subprocess" for module, line in subprocesses(path)
                if _forbidden(layer, module)]
    return bad


def test_design_md_lists_the_eight_layers_each_below_what_it_imports():
    assert list(ALLOWED) == ["core", "fmi", "cosim", "conformance", "analysis", "sweep", "plot", "cli"]
    order = list(ALLOWED)
    for layer, below in ALLOWED.items():
        assert below <= set(order[:order.index(layer)]), f"{layer} may import a layer listed after it"
    assert EXTERNAL["core"] == {"numpy"} and MODULE_EXTERNAL == {"core/mujoco_body.py": {"mujoco"}}
    assert {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()} == set(ALLOWED)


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


def test_the_check_sees_a_higher_layer_started_in_a_subprocess():
    bad = PACKAGE / "fmi" / "_layer_probe.py"
    bad.write_text("import os, subprocess, sys\nfrom subprocess import check_call as cc\n"
                   "subprocess.run([sys.executable, '-m', 'obbcpg.cli', 'build'])\n"
                   "command = [sys.executable, '-m', 'obbcpg.cosim.libcosim']\ncommand += ['x']\n"
                   "subprocess.Popen(command)\n"
                   "os.system('obbcpg run scenarios/hexapod_wave.toml')\n"
                   "cc(['obbcpg', 'check'])\n"
                   "subprocess.run([sys.executable, '-m', 'obbcpg.fmi.signal_table', 'x'])\n"
                   "print('obbcpg.cli')\n")
    try:
        assert violations("fmi") == ["src/obbcpg/fmi/_layer_probe.py:3 starts obbcpg.cli in a subprocess",
                                     "src/obbcpg/fmi/_layer_probe.py:6 starts obbcpg.cosim.libcosim in a subprocess",
                                     "src/obbcpg/fmi/_layer_probe.py:7 starts obbcpg.cli in a subprocess",
                                     "src/obbcpg/fmi/_layer_probe.py:8 starts obbcpg.cli in a subprocess"]
    finally:
        bad.unlink()


def test_design_md_lists_every_module():
    listed = {row[0].strip("`") for row in design_tables(MODULE_HEADER)}
    modules = {str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
               if p.name != "__init__.py" and "data" not in p.relative_to(PACKAGE).parts}
    assert sorted(modules - listed) == [], "modules missing from docs/design.md's table of modules"
    assert sorted(listed - modules) == [], "docs/design.md lists modules that are gone"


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
