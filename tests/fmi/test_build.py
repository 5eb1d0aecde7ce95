"""`obbcpg build`: every folder of fmu_src/ is an FMU, rebuilt only when what it is built from changed."""

import os
import shutil
import subprocess
import sys
import zipfile

import pytest

from obbcpg.fmi import build as fmubuild
from obbcpg.fmi.catalog import discover
from obbcpg.fmi.native import build as fmubuild_native
from obbcpg.fmi.declarations import load_declaration
from obbcpg.paths import DATA, FMU_SRC


def build(dest, *extra, flavour="python"):
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "ObbCpg", "--build-dir", str(dest),
                           "--flavour", flavour, *extra], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_every_folder_with_a_manifest_is_an_fmu():
    assert list(discover()) == ["HexapodCpg", "LegDynamics", "MujocoHexapod", "ObbCpg", "QuadrupedCpg", "SignalTable"]
    assert sorted(p.name for p in FMU_SRC.iterdir() if (p / "fmu.toml").is_file()) == list(discover())


def test_an_unchanged_fmu_is_not_rebuilt_and_force_rebuilds_it(tmp_path):
    assert build(tmp_path) == f"built {tmp_path / 'ObbCpg.fmu'}"
    first = (tmp_path / "ObbCpg.fmu").read_bytes()
    assert build(tmp_path) == f"up to date {tmp_path / 'ObbCpg.fmu'}"
    assert (tmp_path / "ObbCpg.fmu").read_bytes() == first
    assert build(tmp_path, "--force") == f"built {tmp_path / 'ObbCpg.fmu'}"


def test_a_changed_manifest_changes_the_fingerprint(tmp_path):
    repo = tmp_path / "repo"
    shutil.copytree(FMU_SRC / "ObbCpg", repo / "fmu_src" / "ObbCpg")
    declaration = load_declaration(repo / "fmu_src" / "ObbCpg")
    modules = fmubuild.core_modules(repo / "fmu_src" / "ObbCpg" / "ObbCpg.py")
    before = fmubuild.fingerprint(declaration, modules, DATA)
    manifest = repo / "fmu_src" / "ObbCpg" / "fmu.toml"
    manifest.write_text(manifest.read_text().replace("start = 3\n", "start = 4\n", 1))
    assert fmubuild.fingerprint(declaration, modules, DATA) != before


def test_the_fmu_carries_only_the_modules_its_script_imports():
    modules = {str(m) for m in fmubuild.core_modules(FMU_SRC / "ObbCpg" / "ObbCpg.py")}
    assert {"__init__.py", "core/fast.py", "fmi/pythonfmu2.py", "fmi/slave.py", "core/timing.py"} <= modules
    assert not {m for m in modules if m.startswith(("cosim/", "conformance/", "analysis/", "plot/", "cli/"))}
    assert "fmi/build.py" not in modules


def test_an_fmu_without_fingerprint_is_rebuilt(tmp_path):
    with zipfile.ZipFile(tmp_path / "ObbCpg.fmu", "w") as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription/>")
    assert build(tmp_path).startswith("built ")


def test_an_unknown_fmu_name_is_bad_input(tmp_path):
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "Quadcopter", "--build-dir", str(tmp_path)],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip() == ("obbcpg build: unknown FMU 'Quadcopter'; known: HexapodCpg, LegDynamics, MujocoHexapod, "
                                   "ObbCpg, QuadrupedCpg, SignalTable, or the path of an FMU folder of your own "
                                   "(fmu_src/Quadcopter)")


def _readme_recipe(folder):
    """The README's "Adding an FMU is adding a folder" in `folder` (an `obbcpg init` folder's
    layout): its fmu.toml and script blocks in fmu_src/MyriapodCpg/, the quadruped as its network."""
    from conftest import REPO
    from test_docs import blocks

    recipe = {b.text.splitlines()[0].lstrip("# "): b.text for b in blocks(REPO / "README.md")
              if b.text.startswith(("# fmu.toml", "# MyriapodCpg.py"))}
    assert set(recipe) == {"fmu.toml", "MyriapodCpg.py"}
    own = folder / "fmu_src" / "MyriapodCpg"
    own.mkdir(parents=True)
    for name, text in recipe.items():
        (own / name).write_text(text)
    (folder / "models").mkdir()
    shutil.copy(DATA / "models" / "quadruped.toml", folder / "models" / "myriapod.toml")
    return own


def test_the_readme_s_own_fmu_folder_builds_by_its_path_and_runs_its_default_experiment(tmp_path):
    """`obbcpg build fmu_src/MyriapodCpg` from the folder (no checkout: the package's
    _shared), both flavours where a compiler is; a bare fmpy simulate runs its first preset."""
    from fmpy import simulate_fmu

    own = _readme_recipe(tmp_path)
    (own / "model.c").write_text('#include "../_shared/network_cpg_model.c"\n')
    (own / "model_internal.h").write_text('#include "../_shared/network_cpg_internal.h"\n')
    env = {k: v for k, v in os.environ.items() if k != "OBBCPG_BUILD_DIR"}  # ./build of the folder
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "fmu_src/MyriapodCpg"], cwd=tmp_path,
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    built = [tmp_path / "build" / "MyriapodCpg.fmu"]
    if fmubuild_native.compiler() is not None:
        built += [tmp_path / "build" / "native" / f"fmi{v}" / "MyriapodCpg.fmu" for v in (2, 3)]
    assert done.stdout.splitlines() == [f"built {p.relative_to(tmp_path)}" for p in built]
    for fmu in built:
        result = simulate_fmu(str(fmu))
        assert len(result) == 201 and set(result["r_flexor_eff"]) == {3}  # the walk, 3/1


def test_a_folder_that_is_no_fmu_folder_is_bad_input(tmp_path):
    (tmp_path / "fmu_src" / "Nothing").mkdir(parents=True)
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "fmu_src/Nothing"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert done.stderr.startswith("obbcpg build: fmu_src/Nothing: no fmu.toml"), done.stderr


def test_both_flavours_are_built_and_an_unchanged_native_fmu_is_not_rebuilt(tmp_path):
    if fmubuild_native.compiler() is None:
        pytest.skip("no C compiler")
    native = [tmp_path / "native" / f"fmi{v}" / "ObbCpg.fmu" for v in (2, 3)]
    assert build(tmp_path, flavour="all").splitlines() == [f"built {tmp_path / 'ObbCpg.fmu'}"] + \
        [f"built {p}" for p in native]
    assert build(tmp_path, flavour="native").splitlines() == [f"up to date {p}" for p in native]
    assert build(tmp_path, "--force", flavour="native").splitlines() == [f"built {p}" for p in native]


def test_without_a_c_compiler_the_python_flavour_still_builds(tmp_path):
    """One line on stderr, exit 0, the Python FMU built and no native one."""
    env = {**os.environ, "PATH": str(tmp_path / "nothing"), "CC": ""}
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "ObbCpg", "--build-dir", str(tmp_path)],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"built {tmp_path / 'ObbCpg.fmu'}"
    assert done.stderr == ("obbcpg build: no C compiler (cc, gcc or clang; or set CC): "
                           "the native FMUs are not built\n")
    assert not (tmp_path / "native").exists()
    env["CC"] = "no-such-cc"
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "ObbCpg", "--build-dir", str(tmp_path),
                           "--flavour", "native"], capture_output=True, text=True, env=env)
    assert done.returncode == 1 and done.stdout == ""
    assert done.stderr == "obbcpg build: CC = 'no-such-cc' is not on PATH: the native FMUs are not built\n"


def test_cross_says_in_one_line_which_fmu_gets_no_win64_or_darwin_binary(tmp_path):
    """MujocoHexapod links the mujoco wheel's libmujoco, which is for linux only (no zig needed
    to see it: nothing is cross-compiled for it)."""
    if fmubuild_native.compiler() is None:
        pytest.skip("no C compiler")
    try:
        library = fmubuild_native.mujoco_library().library.name
    except fmubuild_native.NoEngine:
        pytest.skip("no mujoco wheel")
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "MujocoHexapod", "--flavour", "native",
                           "--cross", "--build-dir", str(tmp_path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        f"built {tmp_path / 'native' / f'fmi{v}' / 'MujocoHexapod.fmu'} ({platform} only: {library} ships for "
        f"linux only, so no win64 or darwin binary)" for v, platform in ((2, "linux64"), (3, "x86_64-linux"))]
    with zipfile.ZipFile(tmp_path / "native" / "fmi2" / "MujocoHexapod.fmu") as archive:
        assert {name.split("/")[1] for name in archive.namelist() if name.startswith("binaries/")} == {"linux64"}
