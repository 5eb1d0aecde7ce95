"""The native FMUs (FMI 2.0 and 3.0, C): self-contained binaries, standard conformance,
real FMI behaviour (refused initialisation and steps, FMU state), no leaks.

The numbers against the Python cores are test_c_numerics.py's; the scenarios against
their references with the native FMUs are test_native_scenarios.py's.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from obbcpg.fmi.declarations import load_declaration
from obbcpg.paths import FMU_SRC, SCENARIOS

from conftest import NATIVE_NAMES as NAMES  # noqa: E402
from conftest import PHYSICS_NAMES  # noqa: E402
from nativehelp import run_host, valgrind  # noqa: E402

KEYS = [(n, v) for n in NAMES for v in (2, 3)]
IDS = [f"{n}-fmi{v}" for n, v in KEYS]
#: with the physics FMUs (skipped where the mujoco wheel is missing: see test_native_mujoco.py)
ALL_KEYS = KEYS + [(n, v) for n in PHYSICS_NAMES for v in (2, 3)]
ALL_IDS = [f"{n}-fmi{v}" for n, v in ALL_KEYS]


def _fmu(native, key):
    if key not in native:
        pytest.skip(f"{key[0]} was not built (no mujoco wheel)")
    return native[key]


def test_every_declared_fmu_has_a_native_flavour(native):
    from obbcpg.fmi.native.build import native_folders

    assert {n for n, _ in native} | set(PHYSICS_NAMES) == {f.name for f in native_folders()}
    assert {n for n, _ in native} >= set(NAMES)


@pytest.mark.parametrize("key", KEYS, ids=IDS)
def test_binary_needs_no_python(native, key):
    fmu = native[key]
    dynamic = subprocess.run(["readelf", "-d", str(fmu.library)], capture_output=True, text=True, check=True).stdout
    needed = re.findall(r"\(NEEDED\).*\[(.+)\]", dynamic)
    assert not [n for n in needed if "python" in n.lower()], needed
    assert set(needed) <= {"libc.so.6", "libm.so.6"}, needed
    exported = subprocess.run(["nm", "-D", "--defined-only", str(fmu.library)], capture_output=True, text=True,
                              check=True).stdout.split()
    functions = [s for s in exported if re.match(r"^[A-Za-z_]\w*$", s) and not s.isupper() and len(s) > 2]
    assert functions and all(s.startswith(f"fmi{key[1]}") for s in functions), functions


@pytest.mark.parametrize("key", ALL_KEYS, ids=ALL_IDS)
def test_fmpy_validate_and_fmutool_check_are_clean(native, key):
    from fmpy.validation import validate_fmu

    fmu = _fmu(native, key)
    assert validate_fmu(str(fmu.path)) == []
    tool = shutil.which("fmutool") or str(__import__("pathlib").Path(sys.executable).with_name("fmutool"))
    done = subprocess.run([tool, "-input", str(fmu.path), "-check"], capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text
    assert f"compliant with FMI-{key[1]}.0" in text and f"No semantic error against the FMI-{key[1]} standard" in text
    assert "ERROR" not in text, text


@pytest.mark.parametrize("key", ALL_KEYS, ids=ALL_IDS)
def test_model_description_comes_from_the_declaration(native, key):
    from fmpy import read_model_description

    fmu = _fmu(native, key)
    declaration = load_declaration(FMU_SRC / key[0])
    md = read_model_description(str(fmu.path))
    variables = [v for v in md.modelVariables if v.causality != "independent"]
    types = {"Real": ("Real", "Float64"), "Integer": ("Integer", "Int32"), "Boolean": ("Boolean",),
             "String": ("String",)}
    assert [v.name for v in variables] == [v.name for v in declaration.variables]
    for got, want in zip(variables, declaration.variables):
        assert got.valueReference == want.vr and got.causality == want.causality
        assert got.variability == want.variability and got.description == want.description
        assert got.type in types[want.type]
        assert (got.unit if hasattr(got, "unit") else None) == want.unit or (got.declaredType is None and not want.unit)


def _single_plan(fmu, steps: int = 20, h: float = 0.05) -> str:
    outputs = [name for name in fmu.vr if not name.startswith(("r_", "M_i_s", "M_j_s", "gait", "dr_", "s_"))]
    lines = [f"fmu x {fmu.version} {fmu.library} {fmu.token}"]
    declaration = load_declaration(FMU_SRC / fmu.name)
    for v in declaration.variables:
        if v.causality == "output" and v.type != "Boolean":  # the host records Reals and Integers
            lines.append(f"record x {'R' if v.type == 'Real' else 'I'} {v.vr}")
    if fmu.name in ("LegDynamics", "MujocoHexapod"):
        lines.append(f"set x R {fmu.vr['flexor_L1']} 1.0")
        h = 0.01
    lines.append(f"run 0 {steps * h} {h}")
    del outputs
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("key", ALL_KEYS, ids=ALL_IDS)
def test_our_c_host_runs_it_without_python(native, host, key):
    done = run_host(host, _single_plan(_fmu(native, key)))
    assert done.returncode == 0, done.stderr
    rows = [list(map(float, line.split(","))) for line in done.stdout.splitlines()]
    assert len(rows) == 21 and all(math.isfinite(x) for row in rows for x in row)
    assert len({tuple(r[1:]) for r in rows}) > 1  # the outputs move


def _tripod_plan(native, version: int, stop: float = 20.0) -> tuple[str, list[str]]:
    cpg, legs = native[("HexapodCpg", version)], native[("LegDynamics", version)]
    lines = [f"fmu cpg {version} {cpg.library} {cpg.token}", f"fmu legs {version} {legs.library} {legs.token}",
             f"set cpg S {cpg.vr['gait']} tripod", f"set cpg I {cpg.vr['r_flexor']} 1",
             f"set cpg I {cpg.vr['r_extensor']} 1", f"set cpg R {cpg.vr['update_period']} 0.1"]
    columns = []
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        for kind in ("flexor", "extensor"):
            lines.append(f"connect cpg {cpg.vr[f'{kind}_{leg}']} legs {legs.vr[f'{kind}_{leg}']}")
    for name in ("angle_L1", "angle_R3", "contact_L1", "body_velocity", "body_position"):
        lines.append(f"record legs R {legs.vr[name]}")
        columns.append(f"legs.{name}")
    for name in ("flexor_L1", "extensor_R2"):
        lines.append(f"record cpg R {cpg.vr[name]}")
        columns.append(f"cpg.{name}")
    lines.append(f"run 0 {stop} 0.01")
    return "\n".join(lines) + "\n", columns


@pytest.mark.parametrize("version", (2, 3))
def test_c_host_walks_the_tripod_scenario_like_the_reference(native, host, version):
    plan, columns = _tripod_plan(native, version)
    done = run_host(host, plan)
    assert done.returncode == 0, done.stderr
    got = np.array([list(map(float, line.split(","))) for line in done.stdout.splitlines()])
    ref_path = SCENARIOS / "hexapod_tripod_ref.csv"
    header = ref_path.read_text().splitlines()[0].split(",")
    ref = np.loadtxt(ref_path, delimiter=",", skiprows=1)
    assert got.shape[0] == 2001
    rows = np.rint(ref[:, 0] / 0.01).astype(int)  # the reference's output points, on our grid
    assert np.allclose(got[rows, 0], ref[:, 0], atol=1e-9)
    for i, name in enumerate(columns, start=1):
        want = ref[:, header.index(name)]
        span = float(want.max() - want.min())
        assert np.max(np.abs(got[rows, i] - want)) <= 1e-6 + 1e-5 * span, name


# -- valgrind -------------------------------------------------------------------------------
VALGRIND = ["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=definite",
            "--error-exitcode=99"]


def _valgrind_summary(stderr: str) -> tuple[int, int]:
    errors = re.search(r"ERROR SUMMARY: ([\d,]+) errors", stderr)
    lost = re.search(r"definitely lost: ([\d,]+) bytes", stderr)
    return int(errors.group(1).replace(",", "")), int(lost.group(1).replace(",", "")) if lost else 0


@pytest.mark.skipif(valgrind() is None, reason="no valgrind")
@pytest.mark.parametrize("version", (2, 3))
def test_valgrind_thousand_instantiate_free_cycles_every_fmu(native, host, version):
    lines = []
    for name in NAMES:
        fmu = native[(name, version)]
        lines += [f"fmu {name} {version} {fmu.library} {fmu.token}", f"cycles {name} 250"]
    done = run_host(host, "\n".join(lines) + "\n", valgrind=VALGRIND, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.count("cycles 250") == len(NAMES)
    assert _valgrind_summary(done.stderr) == (0, 0), done.stderr[-3000:]


@pytest.mark.skipif(valgrind() is None, reason="no valgrind")
def test_valgrind_whole_tripod_scenario_in_the_c_host(native, host):
    plan, _ = _tripod_plan(native, 3, stop=5.0)
    done = run_host(host, plan, valgrind=VALGRIND, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert _valgrind_summary(done.stderr) == (0, 0), done.stderr[-3000:]


def test_resident_memory_is_flat_over_cycles(native, host):
    fmu = native[("HexapodCpg", 2)]

    def peak(n: int) -> int:
        plan = f"fmu x 2 {fmu.library} {fmu.token}\ncycles x {n}\n"
        script = (f"import resource,subprocess;subprocess.run([{str(host)!r}],input={plan!r},text=True,"
                  "capture_output=True,check=True);print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
        return int(subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                                  check=True).stdout)

    small, large = peak(100), peak(5000)
    assert large - small < 256, (small, large)  # KiB: no growth per cycle
