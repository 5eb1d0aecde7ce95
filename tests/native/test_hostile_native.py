"""The native FMUs under the sanitizers: our hostile harness (tests/native/harness/) compiled with
each FMU's sources and both FMI wrappers by gcc with AddressSanitizer (leaks detected),
UndefinedBehaviorSanitizer, float-cast-overflow and float-divide-by-zero, any report fatal.
It calls every FMI 2 and FMI 3 function in every state, doStep with hostile communication
points, every parameter and input at hostile values, and restores every one-byte mutation
(and seeded field mutations) of a serialised state; each FMU and FMI version must show no
sanitizer report, no hang and no wrong value with OK (docs/internals.md, "Hostile importers").
MujocoHexapod (linked to the wheel's libmujoco, which is not instrumented) runs the arguments
suite only here: each of its cases compiles the MJCF, so the four suites take minutes."""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import pytest

from conftest import NATIVE_NAMES, PHYSICS_NAMES
from nativehelp import SANITIZER_ENV, harness_command

SUITES = ("calls", "arguments", "values", "fuzz")
#: Cases of the calls suite: six states x every function x benign and hostile arguments.
CALLS = {2: 6 * 44 * 2, 3: 6 * 75 * 2}
LINE = re.compile(r"(\w+) fmi([23]) (\w+): (\d+) cases(?: \((\d+) mutations of a (\d+)-byte state, (\d+) accepted\))?, "
                  r"(\d+) sanitizer reports, (\d+) hangs, (\d+) wrong values with OK")


@pytest.fixture(scope="session")
def harnesses(native_build, tmp_path_factory) -> dict:
    """FMU name -> its harness binary, the four compiled in parallel once per session."""
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc: the sanitizer build needs it")
    from obbcpg.paths import FMU_SRC

    out = tmp_path_factory.mktemp("harness")
    names = NATIVE_NAMES + tuple(n for n in PHYSICS_NAMES if (native_build / "gen" / n / "model_data.h").exists())
    jobs = {name: subprocess.Popen(harness_command(FMU_SRC / name, native_build / "gen" / name, out / name, gcc),
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            for name in names}
    for name, job in jobs.items():
        output = job.communicate()[0]
        assert job.returncode == 0, f"{name}: the sanitizer build failed:\n{output}"
    return {name: out / name for name in names}


@pytest.mark.parametrize("name", NATIVE_NAMES + PHYSICS_NAMES)
def test_no_sanitizer_report_hang_or_wrong_value_with_ok(harnesses, name):
    if name not in harnesses:
        pytest.skip(f"{name} was not built: no mujoco wheel")
    suites = ("arguments",) if name in PHYSICS_NAMES else SUITES
    done = subprocess.run([str(harnesses[name]), *suites], capture_output=True, text=True, timeout=600,
                          env={**os.environ, **SANITIZER_ENV})
    rows = [LINE.fullmatch(line) for line in done.stdout.splitlines()]
    assert all(rows) and len(rows) == 2 * len(suites), done.stdout + done.stderr[-4000:]
    for row in rows:
        model, version, suite, cases, mutations, size, accepted, reports, hangs, wrong = row.groups()
        assert (model, reports, hangs, wrong) == (name, "0", "0", "0"), done.stderr[-4000:]
        if suite == "calls":
            assert int(cases) == CALLS[int(version)]
        if suite == "fuzz":  # every byte of the state once, then the seeded field mutations
            assert int(mutations) == int(cases) >= int(size) + 2000 and 0 < int(accepted) < int(mutations)
    assert done.returncode == 0
