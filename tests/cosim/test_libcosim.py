"""libcosim (the Open Simulation Platform's C++ master, through libcosimpy) as a second
master: every scenario, built from the scenario file and loaded from the exported .ssp,
passes `obbcpg check`; with connections it matches the Jacobi reference with initial
exchange. Each run is a subprocess (obbcpg.cosim.libcosim). The hexapod scenarios are
shortened to 3 s here, their references regenerated for that span."""

import re
import shutil
from pathlib import Path

import pytest

from obbcpg import cli
from obbcpg.cosim.libcosim import run_in_subprocess
from obbcpg.cosim.scenario import load_scenario
from obbcpg.cosim.ssp import export_ssp

from conftest import BUILT, SCENARIOS  # noqa: E402

SHORTEN = {"hexapod_wave": {"stop = 20.0": "stop = 3.0"}, "hexapod_tripod": {"stop = 20.0": "stop = 3.0"},
           "hexapod_transitions": {"stop = 60.0": "stop = 3.0", "time = 20.0": "time = 1.0", "time = 40.0": "time = 2.0"}}
CASES = ["paper_fig2a", "paper_fig3", "hexapod_wave", "hexapod_tripod", "hexapod_transitions", "quadruped_walk_trot"]


def scenario_in(folder: Path, name: str) -> Path:
    """The scenario in `folder` with its references: shortened ones with references made for them."""
    text = (SCENARIOS / f"{name}.toml").read_text()
    for old, new in SHORTEN.get(name, {}).items():
        assert old in text
        text = text.replace(old, new)
    path = folder / f"{name}.toml"
    path.write_text(text)
    if name in SHORTEN:
        assert cli.main(["refs", "--update", str(path)]) == 0
    else:
        for ref in SCENARIOS.glob(f"{name}_*"):
            shutil.copy(ref, folder / ref.name)
    return path


@pytest.mark.parametrize("name", CASES)
def test_libcosim_passes_from_the_scenario_and_from_the_ssp(fmus, tmp_path, capsys, name):
    path = scenario_in(tmp_path, name)
    scenario = load_scenario(path)
    ssp = export_ssp(scenario, tmp_path / f"{name}.ssp")
    runs = {"scenario": run_in_subprocess(path, tmp_path / "from_scenario.csv"),
            "ssp": run_in_subprocess(path, tmp_path / "from_ssp.csv", ssp)}
    capsys.readouterr()
    for label, csv in runs.items():
        code = cli.main(["check", str(path), "--result", str(csv)])
        last = capsys.readouterr().out.strip().splitlines()[-1]
        assert code == 0 and re.search(r"PASS \((\d+) of \1 signals pass\)", last), (label, last)
        if scenario.connections:
            assert last.endswith("matches the Jacobi reference with initial exchange"), (label, last)
    assert runs["scenario"].read_text() == runs["ssp"].read_text()
    if scenario.connections:  # with the Gauss-Seidel reference alone (as before issue 14) it fails
        for other in tmp_path.glob(f"{name}_jacobi*_ref.csv"):
            other.unlink()
        assert cli.main(["check", str(path), "--result", str(runs["ssp"])]) == 1
        assert "first failing signal legs." in capsys.readouterr().out.strip().splitlines()[-1]


def test_a_package_libcosim_cannot_load_is_one_line(fmus, tmp_path):
    bad = tmp_path / "bad.ssp"
    bad.write_text("not a zip")
    with pytest.raises(RuntimeError, match=r"exit 1: libcosim: .*paper_fig3.toml: Unable to create execution"):
        run_in_subprocess(SCENARIOS / "paper_fig3.toml", tmp_path / "out.csv", bad)
