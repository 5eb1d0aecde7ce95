"""Fixtures of the native FMU tests: the FMUs built once per session, and our C host."""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from obbcpg.fmi.native.build import NATIVE_BUILD, build_native, compiler, fmi_headers

HOST = Path(__file__).with_name("host.c")
NAMES = ("ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics")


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


def _describe(name: str, version: int, path: Path) -> NativeFmu:
    from fmpy import read_model_description

    md = read_model_description(str(path))
    token = md.guid if version == 2 else md.instantiationToken
    library = NATIVE_BUILD / "gen" / name / f"fmi{version}" / f"{name}.so"
    return NativeFmu(name, version, path, library, token, {v.name: v.valueReference for v in md.modelVariables})


@pytest.fixture(scope="session")
def native() -> dict[tuple[str, int], NativeFmu]:
    """(name, version) -> the built native FMU."""
    if compiler() is None:
        pytest.skip("no C compiler: the native FMUs cannot be built")
    built = build_native()
    return {(b.name, b.version): _describe(b.name, b.version, b.path) for b in built}


@pytest.fixture(scope="session")
def host(tmp_path_factory) -> Path:
    """Our C importer (host.c), compiled without Python."""
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("host") / "host"
    subprocess.run([cc, "-std=c99", "-D_POSIX_C_SOURCE=200809L", "-O1", "-g", f"-I{fmi_headers()}", str(HOST),
                    "-o", str(out), "-ldl"], check=True, capture_output=True)
    return out


def run_host(host: Path, plan: str, env_clean: bool = True, valgrind: list[str] | None = None,
             timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the host on a plan; with env_clean under `env -i` (no Python, no PYTHONPATH)."""
    command = ([*valgrind] if valgrind else []) + [str(host)]
    if env_clean:
        command = ["env", "-i"] + command
    return subprocess.run(command, input=plan, capture_output=True, text=True, timeout=timeout)


def valgrind() -> str | None:
    return shutil.which("valgrind")
