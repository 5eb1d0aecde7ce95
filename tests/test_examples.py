"""The example notebooks run as committed (without outputs: they are made here), where
`obbcpg init` puts them, and import only the stable API (docs/api.md: `obbcpg` itself)."""

import ast

import nbformat
import pytest
from nbclient import NotebookClient

from obbcpg.cli.init import init_folder

from conftest import REPO

NOTEBOOKS = sorted((REPO / "examples").glob("*.ipynb"))


def imported(notebook) -> set[str]:
    """The modules the code cells of `notebook` import."""
    code = "\n".join(cell.source for cell in notebook.cells if cell.cell_type == "code")
    names = set()
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module)
    return names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_a_notebook_imports_only_the_stable_api(path):
    mine = {name for name in imported(nbformat.read(path, as_version=4)) if name.split(".")[0] == "obbcpg"}
    assert mine == {"obbcpg"}, f"{path.name} imports {sorted(mine - {'obbcpg'})}: not in docs/api.md"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_a_notebook_runs_in_a_folder_of_obbcpg_init(native_build, tmp_path, path):
    folder = tmp_path / "mine"
    init_folder(folder)
    before = sorted(folder.rglob("*"))
    notebook = nbformat.read(folder / path.name, as_version=4)  # the copy init wrote
    assert notebook == nbformat.read(path, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert code and all(cell.outputs == [] and cell.execution_count is None for cell in code), \
        f"{path.name}: commit it without outputs"
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(folder)}}).execute()  # raises on a failing cell
    assert sorted(folder.rglob("*")) == before  # it writes no file
    outputs = [output for cell in code for output in cell.outputs]
    images = [output for output in outputs if "image/png" in output.get("data", {})]
    assert images, "no picture drawn"
    if path.name == "transitions.ipynb":
        text = "".join(output.get("text", "") for output in outputs)
        assert "20 s medium 3/1: {'cpg.s_flexor': True, 'cpg.dr_flexor': -2}" in text
        assert "40-60 s: r_flexor 1, mean speed 0.14" in text
        assert "hexapod_transitions: PASS (29 of 29 signals pass)" in text
