"""`obbcpg build --cross`: the win64 and darwin binaries zig cross-compiles go into the same
FMUs and export exactly the FMI functions of the linux64 binary. They are not run here.
Skipped without ziglang (`pip install 'obbcpg[cross]'`, part of the test extra) or LLVM's binutils.

The smallest FMU (ObbCpg), every target. With an empty zig cache (a fresh machine) zig first
builds the C libraries of each target -- MinGW's for Windows is most of it -- into its global
cache: measured 107 s user + 22 s system CPU (943 s of wall time on a 2-core machine loaded
about 6-fold); later runs find them there (11 s, 2 s CPU). `make test` runs it beside the
other tests (pytest-xdist), and its timeout only guards against a hang.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile

import pytest

from obbcpg.fmi.native.build import CROSS, PLATFORM, zig

TOOLS = {"nm": shutil.which("nm"), "llvm-nm": shutil.which("llvm-nm"), "llvm-objdump": shutil.which("llvm-objdump")}
pytestmark = pytest.mark.skipif(zig() is None or not all(TOOLS.values()),
                                reason="needs ziglang (pip install 'obbcpg[cross]'), nm, llvm-nm and llvm-objdump")
FMI = re.compile(r"\b_?(fmi[23][A-Za-z0-9]+)\b")


def exported(path) -> set[str]:
    """The fmi2*/fmi3* functions a binary exports (ELF, PE or Mach-O)."""
    if path.suffix == ".so":
        text = subprocess.run([TOOLS["nm"], "-D", "--defined-only", str(path)], capture_output=True, text=True).stdout
    elif path.suffix == ".dll":
        dump = subprocess.run([TOOLS["llvm-objdump"], "-p", str(path)], capture_output=True, text=True).stdout
        text = dump.split("Export Table:")[1].split("\n\n")[0]
    else:
        text = subprocess.run([TOOLS["llvm-nm"], "--extern-only", "--defined-only", str(path)],
                              capture_output=True, text=True).stdout
    return set(FMI.findall(text))


def test_cross_compiled_binaries_export_the_fmi_functions_of_the_linux_one(tmp_path):
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "ObbCpg", "--flavour", "native", "--cross",
                           "--build-dir", str(tmp_path)], capture_output=True, text=True, timeout=3600)
    assert done.returncode == 0, done.stderr
    for version in (2, 3):
        with zipfile.ZipFile(tmp_path / "native" / f"fmi{version}" / "ObbCpg.fmu") as archive:
            archive.extractall(tmp_path / f"x{version}")
        binaries = tmp_path / f"x{version}" / "binaries"
        platforms = {PLATFORM[version]} | {p[version] for _, _, p in CROSS if version in p}
        assert {p.name for p in binaries.iterdir()} == platforms
        linux = exported(binaries / PLATFORM[version] / "ObbCpg.so")
        assert len(linux) == {2: 44, 3: 75}[version]  # every function fmi2Functions.h / fmi3Functions.h declares
        for platform in platforms - {PLATFORM[version]}:
            (binary,) = (binaries / platform).iterdir()
            assert exported(binary) == linux, (version, platform)
