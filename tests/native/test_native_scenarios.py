"""Every scenario through the native FMUs (FMI 2 and FMI 3) with our master: `obbcpg check`
passes by the same rules as the Python flavour, and the native runs match the Python
flavour's run signal by signal (discrete exact, continuous within 1e-12; the physics
scenarios bit for bit)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.conformance.crosscheck import signal_kinds
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario

from conftest import NATIVE_NAMES, SCENARIOS  # noqa: E402

def _models(path) -> set[str]:
    """The FMUs a scenario file names (by model name, or by file: its stem)."""
    with open(path, "rb") as stream:
        return {Path(i["fmu"]).stem for i in tomllib.load(stream).get("instances", {}).values()}


#: The scenarios whose every FMU has a native model (conftest.NATIVE_NAMES).
NAMES = sorted(p.stem for p in SCENARIOS.glob("*.toml") if _models(p) <= set(NATIVE_NAMES))
#: Largest deviation allowed between the flavours' continuous outputs: both run the same
#: float64 operations in the same order; what remains is libm's last bit (exp, sin, cos).
CONTINUOUS = 1e-12
#: Scenarios with the MuJoCo body: both flavours call the same libmujoco with the same inputs and
#: do the same float64 operations around it, so every signal is equal bit for bit.
PHYSICS = {n for n in NAMES if any("MujocoHexapod" in i["fmu"] for i in
                                   tomllib.loads((SCENARIOS / f"{n}.toml").read_text())["instances"].values())}
#: Compared run against run: all but mujoco_transitions (60 s: a minute of the Python flavour on
#: a loaded machine), whose native runs `obbcpg check` judges above; its gaits' scenarios run
#: every code path of the body.
MATCHED = [n for n in NAMES if n != "mujoco_transitions"]


@pytest.mark.parametrize("flavour", ["native-fmi2", "native-fmi3"])
def test_every_scenario_passes_obbcpg_check_with_the_native_fmus(native_build, capsys, flavour):
    code = cli.main(["check", *(str(SCENARIOS / f"{name}.toml") for name in NAMES), "--fmus", flavour])
    out, err = capsys.readouterr()
    assert code == 0, out + err
    assert all(f"{name}: PASS" in out for name in NAMES) and "FAIL" not in out
    assert f"{len(NAMES)} of {len(NAMES)} scenarios pass" in out


def _run(name: str, flavour: str):
    result = run_scenario(load_scenario(SCENARIOS / f"{name}.toml", fmus=flavour), log=None)
    assert result.complete, result.error
    return result


@pytest.mark.parametrize("name", MATCHED)
def test_native_runs_match_the_python_flavour(native_build, name):
    python, fmi2, fmi3 = (_run(name, f) for f in ("python", "native-fmi2", "native-fmi3"))
    assert fmi2.names == python.names and np.array_equal(fmi2.time, python.time)
    assert np.array_equal(fmi2.values, fmi3.values)  # one model, two wrappers: bit for bit
    kinds = signal_kinds(SCENARIOS / f"{name}.toml")
    for column, signal in enumerate(python.names):
        ours, theirs = fmi2.values[:, column], python.values[:, column]
        if kinds.get(signal) == "continuous" and name not in PHYSICS:
            assert np.max(np.abs(ours - theirs)) <= CONTINUOUS, signal
        else:  # discrete and held outputs, and recorded inputs
            assert np.array_equal(ours, theirs), signal


def test_the_scenario_file_chooses_the_flavour_and_the_command_line_overrides_it(native_build, tmp_path):
    text = (SCENARIOS / "paper_fig2a.toml").read_text()
    path = tmp_path / "paper_fig2a.toml"
    path.write_text(text.replace('description', 'fmus = "native-fmi3"\ndescription', 1))
    native = load_scenario(path)
    assert {i.fmi_version for i in native.instances.values()} == {3}
    assert all("/native/fmi3/" in str(i.fmu) for i in native.instances.values())
    python = load_scenario(path, fmus="python")
    assert {i.fmi_version for i in python.instances.values()} == {2}
    assert all("/native/" not in str(i.fmu) for i in python.instances.values())
