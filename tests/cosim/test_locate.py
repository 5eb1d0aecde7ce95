"""A scenario's `fmu = ...` (cosim.locate): a model name found in the build folder in force
(built once there when the caller asks: the CLI, the API), or a path relative to the
scenario file, with advice that fits when it is wrong."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from obbcpg.cosim.scenario import load_scenario
from obbcpg.paths import BUILD_DIR_VARIABLE

from conftest import BUILT

ONE = """
[experiment]
stop = 0.2
step = 0.1
[instances.obb]
fmu = "{fmu}"
parameters = {{ dr_i = 0, dr_j = 0, s_i = false, s_j = false }}
"""
MODELS = "HexapodCpg, LegDynamics, MujocoHexapod, ObbCpg, QuadrupedCpg, SignalTable"


def scenario(folder: Path, fmu: str, name: str = "one.toml") -> Path:
    path = folder / name
    path.write_text(ONE.format(fmu=fmu))
    return path


def error(path: Path, fmus: str | None = None) -> str:
    with pytest.raises(ValueError) as raised:
        load_scenario(path, fmus=fmus)
    return str(raised.value)


def test_a_model_name_is_the_build_folders_fmu_in_each_flavour(native_build, tmp_path):
    path = scenario(tmp_path, "ObbCpg")
    assert load_scenario(path).instances["obb"].fmu == BUILT / "ObbCpg.fmu"
    assert load_scenario(path, fmus="native").instances["obb"].fmu == BUILT / "native" / "fmi2" / "ObbCpg.fmu"
    assert load_scenario(path, fmus="native-fmi3").instances["obb"].fmu == BUILT / "native" / "fmi3" / "ObbCpg.fmu"


def test_an_unknown_model_name_lists_the_models(fmus, tmp_path):
    path = scenario(tmp_path, "ObbCpq")
    assert error(path) == (f"{path}: instances.obb.fmu = 'ObbCpq': no model of that name (models: {MODELS}); "
                           f"give a model name or the path of an .fmu file")


def test_a_wrong_file_in_a_folder_of_fmus_names_what_is_there(fmus, tmp_path):
    path = scenario(tmp_path, f"{BUILT}/ObbCgp.fmu")
    assert error(path) == (f"{path}: instances.obb.fmu = '{BUILT}/ObbCgp.fmu': no such file ({BUILT}/ObbCgp.fmu); "
                           f"FMUs there: HexapodCpg.fmu, LegDynamics.fmu, MujocoHexapod.fmu, ObbCpg.fmu, "
                           f"QuadrupedCpg.fmu, SignalTable.fmu")


def test_a_path_into_a_missing_folder_says_what_it_is_relative_to(fmus, tmp_path):
    """The FMUs are built: the advice is about the path (and the model name), not `obbcpg build`."""
    (tmp_path / "sub").mkdir()
    path = scenario(tmp_path / "sub", "../build/ObbCpg.fmu")
    message = error(path)
    assert message == (f"{path}: instances.obb.fmu = '../build/ObbCpg.fmu': no such file: the folder "
                       f"{tmp_path}/build does not exist (the path is relative to the scenario's folder "
                       f"{tmp_path}/sub); or name the model, fmu = 'ObbCpg', to use {BUILT}/")
    assert "obbcpg build" not in message


def test_a_file_without_its_native_flavour_says_how_to_build_it(fmus, tmp_path):
    (tmp_path / "ObbCpg.fmu").write_bytes(fmus["ObbCpg"].read_bytes())
    path = scenario(tmp_path, "ObbCpg.fmu")
    assert load_scenario(path).instances["obb"].fmu == tmp_path / "ObbCpg.fmu"
    assert error(path, "native") == (
        f"{path}: instances.obb.fmu = 'ObbCpg.fmu': no native flavour of it ({tmp_path}/native/fmi2/ObbCpg.fmu "
        f"does not exist): build the native flavour beside it (`obbcpg build --flavour native`, needs a C compiler)")


def test_loading_builds_a_missing_model_only_when_asked(tmp_path, monkeypatch, capfd):
    build = tmp_path / "mine"
    monkeypatch.setenv(BUILD_DIR_VARIABLE, str(build))
    path = scenario(tmp_path, "ObbCpg")
    assert error(path) == (f"{path}: instances.obb.fmu = 'ObbCpg': {build}/ObbCpg.fmu is not built; build it with "
                           f"`obbcpg build ObbCpg --flavour python --build-dir {build}`")
    assert not build.exists() and capfd.readouterr().err == ""
    assert load_scenario(path, build_missing=True).instances["obb"].fmu == build / "ObbCpg.fmu"
    assert capfd.readouterr().err == f"building {build}/ObbCpg.fmu (first use of ObbCpg in {build}/)\n"
    assert sorted(p.name for p in build.iterdir()) == ["ObbCpg.fmu"]


def run_cli(args, build: Path, env_extra=None):
    env = {**os.environ, BUILD_DIR_VARIABLE: str(build), **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "obbcpg.cli", *map(str, args)], capture_output=True, text=True,
                          env=env)


def test_a_missing_model_is_built_once_into_the_build_folder(tmp_path):
    build = tmp_path / "mine"
    path = scenario(tmp_path, "ObbCpg")
    first = run_cli(["run", path, "--no-plots", "--out", tmp_path / "out"], build)
    assert first.returncode == 0, first.stderr
    assert first.stderr == f"building {build}/ObbCpg.fmu (first use of ObbCpg in {build}/)\n"
    assert sorted(p.name for p in build.iterdir()) == ["ObbCpg.fmu"]
    again = run_cli(["run", path, "--no-plots", "--out", tmp_path / "out"], build)
    assert again.returncode == 0 and again.stderr == ""


def test_without_a_compiler_a_missing_native_model_names_the_command(tmp_path):
    build = tmp_path / "mine"
    path = scenario(tmp_path, "ObbCpg")
    done = run_cli(["run", path, "--fmus", "native-fmi3", "--no-plots", "--build-dir", build], build,
                   {"PATH": str(tmp_path / "nothing"), "CC": ""})
    assert done.returncode == 2
    assert done.stderr.splitlines()[-1] == (
        f"obbcpg run: {path}: instances.obb.fmu = 'ObbCpg': {build}/native/fmi3/ObbCpg.fmu is not built (no C "
        f"compiler (cc, gcc or clang; or set CC): the native FMUs are not built); build it with "
        f"`obbcpg build ObbCpg --flavour native --build-dir {build}`")
