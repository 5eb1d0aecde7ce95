"""Helpers of the native FMU tests: running our C host (its fixture is in tests/conftest.py)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path


def run_host(host: Path, plan: str, env_clean: bool = True, valgrind: list[str] | None = None,
             timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the host on a plan; with env_clean under `env -i` (no Python, no PYTHONPATH)."""
    command = ([*valgrind] if valgrind else []) + [str(host)]
    if env_clean:
        command = ["env", "-i"] + command
    return subprocess.run(command, input=plan, capture_output=True, text=True, timeout=timeout)


def valgrind() -> str | None:
    return shutil.which("valgrind")


#: The sanitizers of the hostile harness; any report ends the process (-fno-sanitize-recover).
SANITIZE = ("-fsanitize=address,undefined,float-cast-overflow,float-divide-by-zero", "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer", "-g", "-O1")
HARNESS = Path(__file__).resolve().parent / "harness"
#: What the harness's children report with (a sanitizer's exit code tells which one spoke).
SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:detect_stack_use_after_return=1:exitcode=23",
                 "UBSAN_OPTIONS": "print_stacktrace=1:exitcode=24"}


def harness_command(folder: Path, gen: Path, output: Path, cc: str, root: Path | None = None) -> list[str]:
    """The gcc command that builds tests/native/harness/ with one native FMU's sources (its
    `gen` folder: generated headers; both FMI wrappers) under the sanitizers into `output`."""
    from obbcpg.fmi.declarations import load_declaration
    from obbcpg.fmi.native import build

    root = root or build.DATA
    declaration = load_declaration(folder)
    command = build.compile_command(declaration, 2, gen, output, [cc], root)
    sources = {str(p) for v in build.VERSIONS for p in build._sources(declaration, v)}
    flags = [c for c in command if c.startswith(("-D", "-I", "-std", "-ffp-contract"))]
    libraries = ["-lm"]
    for engine in build.engines(declaration):  # the wheel's library, found where it is installed
        libraries[:0] = [str(engine.library), f"-Wl,-rpath,{engine.library.parent}"]
    return [cc, *SANITIZE, *flags, f"-I{HARNESS}", *sorted(sources), *map(str, sorted(HARNESS.glob("*.c"))),
            "-o", str(output), *libraries]
