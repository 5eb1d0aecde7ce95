"""Shared test set-up.

The FMUs are built once per session, by `obbcpg build` in a separate process, into a
temporary folder (never the checkout's build/): the `fmus` fixture (Python flavour), and
in the same build the native flavour under its native/ (`native_build`; skipped without a
C compiler). That folder is the session's build folder ($OBBCPG_BUILD_DIR, inherited by
the commands the tests start), so a scenario's `fmu = "X"` names the session's FMU X.
Beside it sits a copy of scenarios/ -- scenario files and reference traces -- that tests
read (and may edit) as SCENARIOS, and the session's private cache ($OBBCPG_CACHE_DIR). The whole folder is removed when the session ends.
"""

import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

from obbcpg.paths import BUILD_DIR_VARIABLE, CACHE_DIR_VARIABLE
from obbcpg.paths import SCENARIOS as COMMITTED_SCENARIOS

REPO = Path(__file__).resolve().parents[1]  #: the checkout
WORK = Path(tempfile.mkdtemp(prefix="obbcpg-tests-"))
BUILT = WORK / "build"  #: the session's FMUs (native flavour: BUILT / "native" / "fmi2" | "fmi3")
os.environ[BUILD_DIR_VARIABLE] = str(BUILT)
os.environ[CACHE_DIR_VARIABLE] = str(WORK / "cache")  #: the session's private cache (the C kernel, sweep workers' FMUs)
SCENARIOS = WORK / "scenarios"  #: copies of scenarios/
shutil.copytree(COMMITTED_SCENARIOS, SCENARIOS)

NATIVE_NAMES = ("ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics", "SignalTable")  #: the FMUs with a native model
#: the native physics FMUs: built where the mujoco wheel (its libmujoco) is installed
PHYSICS_NAMES = ("MujocoHexapod",)
HOST = Path(__file__).parent / "native" / "host.c"  #: our C importer, for the native FMUs

__all__ = ["REPO", "BUILT", "SCENARIOS", "COMMITTED_SCENARIOS", "NATIVE_NAMES", "PHYSICS_NAMES"]


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(WORK, ignore_errors=True)


@pytest.fixture(scope="session")
def fmus() -> dict[str, Path]:
    """Build every FMU of fmu_src/ into BUILT; model name -> path."""
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "--build-dir", str(BUILT)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return {p.stem: p for p in sorted(BUILT.glob("*.fmu"))}


# -- the native flavour -------------------------------------------------------------------
@pytest.fixture(scope="session")
def native_build(fmus) -> Path:
    """BUILT / "native": the native FMUs (fmi2/, fmi3/, gen/) the `fmus` build made too."""
    from obbcpg.fmi.native.build import compiler

    if compiler() is None:
        pytest.skip("no C compiler: the native FMUs are not built")
    return BUILT / "native"


@dataclass(frozen=True)
class NativeFmu:
    name: str
    version: int
    path: Path       #: the .fmu
    library: Path    #: its binary, as built (the same bytes as inside the .fmu)
    token: str       #: GUID / instantiationToken
    vr: dict         #: variable name -> value reference

    def variable(self, name: str):
        return self.vr[name]


@pytest.fixture(scope="session")
def native(native_build) -> dict[tuple[str, int], NativeFmu]:
    """(name, FMI version) -> the session's native FMU (the physics FMUs where they were built)."""
    from fmpy import read_model_description

    out = {}
    for name in NATIVE_NAMES + PHYSICS_NAMES:
        for version in (2, 3):
            path = native_build / f"fmi{version}" / f"{name}.fmu"
            if name in PHYSICS_NAMES and not path.exists():
                continue
            md = read_model_description(str(path))
            out[name, version] = NativeFmu(
                name, version, path, native_build / "gen" / name / f"fmi{version}" / f"{name}.so",
                md.guid if version == 2 else md.instantiationToken,
                {v.name: v.valueReference for v in md.modelVariables})
    return out


@pytest.fixture(scope="session")
def host(native_build, tmp_path_factory) -> Path:
    """Our C importer (tests/native/host.c), compiled without Python."""
    from obbcpg.fmi.native.build import compiler, fmi_headers

    out = tmp_path_factory.mktemp("host") / "host"
    subprocess.run([compiler(), "-std=c99", "-D_POSIX_C_SOURCE=200809L", "-O1", "-g", f"-I{fmi_headers()}",
                    str(HOST), "-o", str(out), "-ldl"], check=True, capture_output=True)
    return out
