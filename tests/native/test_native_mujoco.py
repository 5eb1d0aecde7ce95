"""The native MujocoHexapod (C against the mujoco wheel's libmujoco, FMI 2.0 and 3.0): an FMU
that carries MuJoCo and finds it through $ORIGIN, runs in a C host under `env -i`, gives the
bits of the Python core (obbcpg.core.mujoco_body, what the Python flavour runs) in both FMI
versions, replays from a saved state, refuses corrupt states, bad parameters and bad steps
with one line. fmpy validate, fmutool and the modelDescription are test_native_fmus.py's;
the scenarios through it are test_native_scenarios.py's.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from obbcpg.fmi.native import build as native_build_module

from fmuhelp import BAD_PHYSICS_OPTIONS, EDGE_PHYSICS_OPTIONS  # noqa: E402
from nativehelp import run_host, valgrind  # noqa: E402
from test_native_behaviour import Api, status_of  # noqa: E402

NAME = "MujocoHexapod"
VERSIONS = (2, 3)
PLATFORM = {2: "linux64", 3: "x86_64-linux"}
#: What glibc provides; libmujoco needs nothing else (the wheel links libstdc++ statically).
GLIBC = {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "librt.so.1", "ld-linux-x86-64.so.2"}
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
H = 0.01  #: s, the communication step of these tests (20 physics steps of the default 0.5 ms)


@pytest.fixture(scope="module")
def mujoco_fmus(native):
    if (NAME, 2) not in native:
        pytest.skip("MujocoHexapod was not built: no mujoco wheel")
    return {v: native[NAME, v] for v in VERSIONS}


@pytest.fixture
def api(mujoco_fmus, tmp_path):
    opened = []

    def make(version, instance="body"):
        a = Api(mujoco_fmus[version], tmp_path / f"u{version}{len(opened)}", instance)
        opened.append(a)
        return a

    yield make
    for a in opened:
        a.close()


def _dynamic(path) -> tuple[set[str], list[str], list[str]]:
    text = subprocess.run(["readelf", "-d", str(path)], capture_output=True, text=True, check=True).stdout
    return (set(re.findall(r"\(NEEDED\).*\[(.+)\]", text)), re.findall(r"\(RUNPATH\).*\[(.+)\]", text),
            re.findall(r"\(RPATH\).*\[(.+)\]", text))


@pytest.mark.parametrize("version", VERSIONS)
def test_binary_needs_only_glibc_and_the_libmujoco_it_carries(mujoco_fmus, tmp_path, version):
    fmu = mujoco_fmus[version]
    wheel = native_build_module.mujoco_library().library
    with zipfile.ZipFile(fmu.path) as archive:
        names = set(archive.namelist())
        archive.extractall(tmp_path)
    folder = tmp_path / "binaries" / PLATFORM[version]
    assert names == {"modelDescription.xml", f"binaries/{PLATFORM[version]}/{NAME}.so",
                     f"binaries/{PLATFORM[version]}/{wheel.name}"}
    needed, runpath, rpath = _dynamic(folder / f"{NAME}.so")
    assert needed == {wheel.name, "libm.so.6", "libc.so.6"} and runpath == ["$ORIGIN"] and rpath == []
    shipped_needs, _, _ = _dynamic(folder / wheel.name)
    assert shipped_needs <= GLIBC, shipped_needs
    assert (folder / wheel.name).read_bytes() == wheel.read_bytes()
    exported = subprocess.run(["nm", "-D", "--defined-only", str(folder / f"{NAME}.so")], capture_output=True,
                              text=True, check=True).stdout.split()
    functions = [s for s in exported if re.match(r"^[A-Za-z_]\w*$", s) and not s.isupper() and len(s) > 2]
    assert functions and all(s.startswith(f"fmi{version}") for s in functions), functions


def _host_plan(library, fmu, stop=0.5) -> str:
    lines = [f"fmu body {fmu.version} {library} {fmu.token}", f"set body R {fmu.vr['flexor_L1']} 1.0",
             f"set body R {fmu.vr['extensor_R2']} 0.75"]
    lines += [f"record body R {fmu.vr[n]}" for n in ("body_x", "body_z", "angle_L1", "lift_L1", "contact_R2",
                                                       "stability_margin", "energy")]
    return "\n".join(lines + [f"run 0 {stop} {H}"]) + "\n"


@pytest.mark.parametrize("version", VERSIONS)
def test_the_extracted_fmu_runs_in_the_c_host_under_env_i_and_not_without_its_libmujoco(mujoco_fmus, host, tmp_path,
                                                                                      version):
    fmu = mujoco_fmus[version]
    with zipfile.ZipFile(fmu.path) as archive:
        archive.extractall(tmp_path / "fmu")
    library = tmp_path / "fmu" / "binaries" / PLATFORM[version] / f"{NAME}.so"
    done = run_host(host, _host_plan(library, fmu))
    assert done.returncode == 0, done.stderr
    rows = np.array([list(map(float, line.split(","))) for line in done.stdout.splitlines()])
    assert rows.shape == (51, 8) and np.isfinite(rows).all()
    assert rows[-1, 6] > 0 and len(set(rows[:, 3])) > 10  # energy spent, the L1 hip moves
    # what fmpy gets from the same FMU and inputs: the same bits
    a = Api(fmu, tmp_path / "fmpy")
    a.init()
    a.set(flexor_L1=1.0, extensor_R2=0.75)
    names = ("body_x", "body_z", "angle_L1", "lift_L1", "contact_R2", "stability_margin", "energy")
    for k in range(50):
        a.step(k * H, H)
    assert [a.get(n) for n in names] == rows[-1, 1:].tolist()
    a.close()
    # the binary alone, without the library beside it: nothing else on the machine provides it
    alone = tmp_path / "alone" / f"{NAME}.so"
    alone.parent.mkdir()
    shutil.copyfile(library, alone)
    failed = run_host(host, _host_plan(alone, fmu))
    assert failed.returncode == 1 and "libmujoco.so" in failed.stderr, failed.stderr


def _tripod(t: float) -> dict[str, float]:
    """Alternating tripods of 0.1 s: L1 R2 L3 swing, then R1 L2 R3."""
    first = int(t / 0.1 + 1e-9) % 2 == 0
    out = {}
    for leg in LEGS:
        swing = (leg in ("L1", "R2", "L3")) == first
        out[f"flexor_{leg}"], out[f"extensor_{leg}"] = (1.0, 0.0) if swing else (0.0, 1.0)
    return out


def test_both_fmi_versions_give_the_python_cores_bits(api):
    from obbcpg.core import mujoco_body
    from obbcpg.paths import MODELS

    steps = 150
    body = mujoco_body.MujocoBody(MODELS / "mujoco_hexapod.xml")
    names = list(body.outputs())
    want = [[body.outputs()[n] for n in names]]
    for k in range(steps):
        body.step(k * H, H, _tripod(k * H))
        want.append([body.outputs()[n] for n in names])
    for version in VERSIONS:
        a = api(version)
        a.init()
        got = [[a.get(n) for n in names]]
        for k in range(steps):
            a.set(**_tripod(k * H))
            a.step(k * H, H)
            got.append([a.get(n) for n in names])
        assert np.array_equal(np.array(got), np.array(want)), version
    assert want[-1][names.index("body_x")] > want[0][names.index("body_x")]  # it walked
    assert {row[names.index("contact_L1")] for row in want} == {0.0, 1.0}  # L1 lifted and landed


@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_state_get_set_and_serialise_replay_identically(api, version):
    a = api(version)
    a.init()
    for k in range(20):
        a.set(**_tripod(k * H))
        a.step(k * H, H)
    state = a.get_state()
    data = a.serialize(state)
    at_state = a.outputs()

    def run_on():
        trace = []
        for k in range(20, 45):
            a.set(**_tripod(k * H))
            a.step(k * H, H)
            trace.append(a.outputs())
        return trace

    first = run_on()
    a.set_state(state)
    assert run_on() == first
    b = api(version, "other")  # a fresh instance takes the serialised state too
    b.init()
    restored = b.deserialize(data)
    b.set_state(restored)
    assert b.outputs() == at_state
    trace = []
    for k in range(20, 45):
        b.set(**_tripod(k * H))
        b.step(k * H, H)
        trace.append(b.outputs())
    assert trace == first
    a.free_state(state)
    b.free_state(restored)


@pytest.mark.parametrize("version", VERSIONS)
def test_a_corrupt_or_foreign_state_is_refused_and_nothing_changes(api, native, tmp_path, version):
    a = api(version)
    a.init()
    a.set(flexor_L1=1.0)
    for k in range(10):
        a.step(k * H, H)
    angle = a.get("angle_L1")
    data = a.serialize(a.get_state())
    packed = struct.pack("<d", angle)
    first = data.find(packed)
    second = data.find(packed, first + 8)
    assert first > 0 and second > first  # the output, then MuJoCo's qpos in the physics state
    before = a.outputs()
    nan = struct.pack("<d", math.nan)
    huge = struct.pack("<d", 1.0000000001e10)  # just beyond MuJoCo's mjMAXVAL
    cases = [(data[:first] + nan + data[first + 8:], "corrupt FMU state (variable angle_L1 (value reference"),
             (data[:first] + struct.pack("<d", angle + 0.1) + data[first + 8:],
              "corrupt FMU state (outputs are not those of the model's state)"),
             (data[:second] + nan + data[second + 8:], "= nan: MuJoCo's state must be finite, within 1e+10"),
             (data[:second] + huge + data[second + 8:], "= 10000000001.0: MuJoCo's state must be finite, within 1e+10"),
             (data[:-8], "bytes; a state of this MujocoHexapod build has"),
             (data + b"\0" * 8, "bytes; a state of this MujocoHexapod build has")]
    legs = Api(native["LegDynamics", version], tmp_path / "legs", "legs")
    legs.init()
    cases.append((legs.serialize(legs.get_state()), "a state of LegDynamics"))
    legs.close()
    for bad, message in cases:
        a.messages.clear()
        assert status_of(lambda: a.deserialize(bad)) == 3
        assert len(a.messages) == 1 and message in a.messages[0][1], a.messages
    assert a.outputs() == before
    a.deserialize(data)  # the untouched bytes are accepted


@pytest.mark.parametrize("version", VERSIONS)
def test_a_step_that_mujoco_would_restart_is_refused_with_the_state_kept(api, version, tmp_path, monkeypatch):
    """A restored hip angular velocity of 1e9 rad/s (within mjMAXVAL, and no output shows it, so
    the state is taken): the step then asks an acceleration beyond mjMAXVAL, at which MuJoCo
    would reset the body to its start and go on; the FMU refuses the step instead. (MuJoCo's warning writes no
    MUJOCO_LOG.TXT in the working directory: issue 35.)"""
    monkeypatch.chdir(tmp_path)
    a = api(version)
    a.init()
    a.set(flexor_L1=1.0)
    for k in range(10):
        a.step(k * H, H)
    data = a.serialize(a.get_state())
    packed = struct.pack("<d", a.get("angle_L1"))
    at = data.find(packed, data.find(packed) + 8)  # yaw_L1's qpos in MuJoCo's state
    at += 8 * 18  # its qvel: after the 19 qpos (the free joint's 7, the 12 hinges), dof 6 + 0
    state = a.deserialize(data[:at] + struct.pack("<d", 1e9) + data[at + 8:])
    a.set_state(state)
    before = a.outputs()
    a.messages.clear()
    assert status_of(lambda: a.step(0.1, H)) == 2
    assert a.messages == [(2, "MujocoHexapod 'body': MuJoCo found a bad acceleration (not finite or beyond 1e+10) "
                              "in the step from t = 0.1 s; step from t = 0.1 s refused, state kept")], a.messages
    assert a.outputs() == before
    assert not os.path.lexists(tmp_path / "MUJOCO_LOG.TXT")
    a.free_state(state)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("parameters, message", BAD_PHYSICS_OPTIONS)
def test_bad_parameter_refuses_initialisation_with_one_line(api, version, parameters, message):
    a = api(version)
    assert status_of(lambda: a.init(**parameters)) == 3
    assert a.messages == [(3, f"MujocoHexapod 'body': {message}; initialisation refused")], a.messages


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("parameters", EDGE_PHYSICS_OPTIONS)
def test_the_limits_themselves_start(api, version, parameters):
    a = api(version)
    a.init(**parameters)
    a.step(0.0, 0.001)
    assert a.messages == [] and math.isfinite(a.get("body_z"))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("inputs, t, h, message", [
    ({"extensor_R2": 1.5}, 0.1, H, "extensor_R2 = 1.5 at t = 0.1 s: a muscle command must lie in [0, 1] "
                                   "(no saturation)"),
    ({"flexor_L3": math.nan}, 0.1, H, "flexor_L3 = nan at t = 0.1 s: a muscle command must be finite, in [0, 1]"),
    ({}, 0.1, 0.00025, "communication step h = 0.00025 s: not a multiple of physics_step = 0.0005 s "
                       "(within a relative 1e-09)"),
    ({}, 0.1, 50.0005, "communication step h = 50.0005 s needs 100001 physics steps of physics_step = 0.0005 s; "
                       "at most 100000 per step"),
    ({}, 0.1, 0.5005, "communication step h = 0.5005 s needs 100100 physics steps x solver iterations "
                      "(physics_step = 0.0005 s, solver_iterations = 100); at most 100000 per step"),
    ({}, 0.1, -H, "communicationStepSize = -0.01: must be finite and > 0"),  # the wrapper's checks, as every FMU's
    ({}, 0.2, H, "currentCommunicationPoint = 0.2 s: the instance is at t = 0.09999999999999999 s"),  # 10 x 0.01
])
def test_bad_step_is_refused_with_the_state_kept(api, version, inputs, t, h, message):
    a, b = api(version), api(version, "ref")
    for x in (a, b):
        x.init()
        x.set(flexor_L1=1.0)
        for k in range(10):
            x.step(k * H, H)
    before = a.outputs()
    a.set(**inputs)
    assert status_of(lambda: a.step(t, h)) == 2
    assert a.messages == [(2, f"MujocoHexapod 'body': {message}; step from t = {t:g} s refused, state kept")]
    assert a.outputs() == before
    a.set(extensor_R2=0.0, flexor_L3=0.0)
    for x in (a, b):
        for k in range(10, 20):
            x.step(k * H, H)
    assert a.outputs() == b.outputs()


def test_without_the_mujoco_wheel_the_build_says_so_in_one_line_and_builds_the_rest(native_build, monkeypatch,
                                                                                   capsys):
    from obbcpg import cli

    monkeypatch.setenv("OBBCPG_BUILD_DIR", str(native_build.parent))  # what --build-dir sets, restored after
    monkeypatch.setattr(native_build_module.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(native_build_module.NoEngine):
        native_build_module.mujoco_library()
    code = cli.main(["build", "ObbCpg", NAME, "--flavour", "native", "--build-dir", str(native_build.parent)])
    out, err = capsys.readouterr()
    assert code == 0
    assert err == "obbcpg build: no mujoco package (pip install mujoco): the native physics FMUs are not built\n"
    assert out.splitlines() == [f"up to date {native_build / f'fmi{v}' / 'ObbCpg.fmu'}" for v in VERSIONS]


def test_a_mujoco_package_without_its_library_is_named(monkeypatch, tmp_path):
    from importlib.machinery import ModuleSpec

    (tmp_path / "mujoco").mkdir()
    spec = ModuleSpec("mujoco", None, origin=str(tmp_path / "mujoco" / "__init__.py"))
    monkeypatch.setattr(native_build_module.importlib.util, "find_spec", lambda name: spec)
    with pytest.raises(native_build_module.NoEngine) as error:
        native_build_module.mujoco_library()
    assert str(error.value) == (f"the mujoco package in {tmp_path / 'mujoco'} has no libmujoco.so.* with "
                                "include/mujoco/mujoco.h: the native physics FMUs are not built")


@pytest.mark.skipif(valgrind() is None, reason="no valgrind")
def test_valgrind_no_memory_error_and_nothing_lost_per_instance(mujoco_fmus, host):
    fmu = mujoco_fmus[3]
    command = ["valgrind", "--tool=memcheck", "--leak-check=full", "--errors-for-leak-kinds=none",
               f"--suppressions={Path(__file__).with_name('ld_so_runpath.supp')}", "--error-exitcode=99"]

    def lost(cycles: int) -> int:
        plan = f"fmu body 3 {fmu.library} {fmu.token}\ncycles body {cycles}\n"
        done = run_host(host, plan, valgrind=command, timeout=300)
        assert done.returncode == 0 and "ERROR SUMMARY: 0 errors" in done.stderr, done.stderr[:6000]
        return int(re.search(r"definitely lost: ([\d,]+) bytes", done.stderr).group(1).replace(",", ""))

    # libmujoco keeps what it allocates once per process (while it loads, at its first model);
    # an instance (mjModel, mjData, ours) leaves nothing
    assert lost(1) == lost(3)


@pytest.mark.parametrize("version", VERSIONS)
def test_instances_interleaved_in_one_process_and_a_reset_one_run_as_alone(api, version):
    """Each instance has its own MuJoCo workspace: two stepped in turn with other inputs each
    give their own runs; after reset and a new initialisation an instance replays its first."""
    a, b = api(version, "a"), api(version, "b")

    def run(x, commands, steps=30):
        x.init()
        trace = []
        for k in range(steps):
            x.set(**commands(k * H))
            x.step(k * H, H)
            trace.append(x.outputs())
        return trace

    alone_a, alone_b = run(a, _tripod), run(b, lambda t: _tripod(t + 0.1))
    a.slave.reset()
    b.slave.reset()
    a.init()
    b.init()
    together_a, together_b = [], []
    for k in range(30):
        for x, commands, trace in ((a, _tripod, together_a), (b, lambda t: _tripod(t + 0.1), together_b)):
            x.set(**commands(k * H))
            x.step(k * H, H)
            trace.append(x.outputs())
    assert together_a == alone_a and together_b == alone_b and alone_a != alone_b
