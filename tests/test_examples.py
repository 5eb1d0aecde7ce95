"""The example notebooks run as committed (without outputs: they are made here)."""


import nbformat
import pytest
from nbclient import NotebookClient

from conftest import REPO

NOTEBOOKS = sorted((REPO / "examples").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_a_notebook_runs_from_an_empty_folder(native_build, tmp_path, path):
    notebook = nbformat.read(path, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert code and all(cell.outputs == [] and cell.execution_count is None for cell in code), \
        f"{path.name}: commit it without outputs"
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()  # raises on a failing cell
    assert list(tmp_path.iterdir()) == []  # it writes no file
    outputs = [output for cell in code for output in cell.outputs]
    images = [output for output in outputs if "image/png" in output.get("data", {})]
    assert images, "no picture drawn"
    if path.name == "transitions.ipynb":
        text = "".join(output.get("text", "") for output in outputs)
        assert "20 s medium 3/1: {'cpg.s_flexor': True, 'cpg.dr_flexor': -2}" in text
        assert "40-60 s: r_flexor 1, mean speed 0.14" in text
        assert "hexapod_transitions: PASS (29 of 29 signals pass)" in text
