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
                                   "ObbCpg, QuadrupedCpg, SignalTable")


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
