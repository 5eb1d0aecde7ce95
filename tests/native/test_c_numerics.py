"""The C numerics of the native FMUs (cpg_core, legs_core) against the Python cores.

A small C driver (numerics_harness.c, compiled here with gcc) runs the C code on inputs
written to its stdin and prints every double with %.17g, so it reads back exactly:
firing sequences and potentials must equal FastCpg's bit for bit, the legs must follow
LegModel within 1e-9 (the stability margin bit for bit), and every refusal must give the Python core's message with the
state kept.
"""

from __future__ import annotations

import math
import random
import shutil
import subprocess
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from obbcpg.core.exact import ExactCpg
from obbcpg.core.fast import FastCpg
from obbcpg.core import stability
from obbcpg.core.legs import COMMANDS, LEGS, OUTPUTS, UNITS, LegModel, LegParams, _expm, check_parameter, \
    discretise, load_leg_params
from obbcpg.core.network import load
from obbcpg.core.params import EdgeParams, check_update_period
from obbcpg.core.simulate import periodic_orbit
from obbcpg.core.timing import last_update_within
from obbcpg.core.topology import OBB, Topology
from obbcpg.fmi.native.build import C_MODELS, C_WRAPPERS
from obbcpg.fmi.native.codegen import legs_tables
from obbcpg.paths import LEG_PARAMS, MODELS

HARNESS = Path(__file__).with_name("numerics_harness.c")
#: The legs' largest allowed deviation from LegModel (m, rad, m/s).
LEG_TOLERANCE = 1e-9

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc to compile the C numerics")


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    """run(commands) -> the harness's output lines, one per command (legs_drive: one per step)."""
    folder = tmp_path_factory.mktemp("native_numerics")
    (folder / "legs_tables.h").write_text(legs_tables())
    exe = folder / "harness"
    sources = [str(C_MODELS / f"{name}.c") for name in ("cpg_core", "legs_core", "stability")]
    build = subprocess.run(
        ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", f"-I{folder}", f"-I{C_MODELS}",
         f"-I{C_WRAPPERS}", str(HARNESS), *sources, "-lm", "-o", str(exe)],
        capture_output=True, text=True)
    assert build.returncode == 0, build.stderr

    def run(commands: list[str] | str) -> list[str]:
        text = commands if isinstance(commands, str) else "\n".join(commands) + "\n"
        done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return done.stdout.splitlines()

    return run


# -- the network ---------------------------------------------------------------------------
def network_lines(topology: Topology, r, potentials) -> list[str]:
    """Harness commands that build `topology` with start reversibilities and potentials."""
    ends = " ".join(f"{a} {b}" for a, b in topology.edges)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # start potentials that do not sum to 1 are allowed
        fast = FastCpg(topology, r, potentials)
    values = " ".join(repr(float(x)) for x in fast.M.ravel())  # the doubles FastCpg starts from
    return [f"names {' '.join(topology.neurons)}", f"topology {len(topology.neurons)} {len(topology.edges)} {ends}",
            f"init {' '.join(map(str, r))} {values}"]


def bits(v) -> str:
    return "".join("1" if x else "0" for x in v)


def python_run(topology, r, potentials, updates, transitions=None):
    """FastCpg's firing strings for updates 0..updates and its final potentials."""
    transitions = transitions or {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cpg = FastCpg(topology, r, potentials)
    fired = [bits(cpg.v)]
    for k in range(1, updates + 1):
        fired.append(bits(cpg.step(transitions.get(k))))
    return fired, cpg


def c_run(harness, topology, r, potentials, updates, transitions=None):
    """The harness's firing strings for updates 0..updates and its final state line."""
    transitions = transitions or {}
    lines = network_lines(topology, r, potentials)
    for k in range(1, updates + 1):
        lines.append(f"step {' '.join(map(str, transitions[k]))}" if k in transitions else "step -")
    lines.append("state")
    out = harness(lines)
    assert out[2].startswith("ok v="), out[2]
    fired = [out[2].removeprefix("ok v=")] + [line.removeprefix("v=") for line in out[3:-1]]
    return fired, out[-1]


def assert_same_state(cpg: FastCpg, state: str) -> None:
    """The harness's `state` line equals FastCpg's k, r, v and potentials (bit for bit)."""
    fields = dict(item.split("=", 1) for item in state.split())
    assert int(fields["k"]) == cpg.k
    assert [int(x) for x in fields["r"].split(",")] == list(cpg.r)
    assert fields["v"] == bits(cpg.v)
    assert [float(x) for x in fields["M"].split(",")] == cpg.M.ravel().tolist()


NETWORKS = {name: load(MODELS / f"{name}.toml") for name in ("hexapod", "quadruped")}
PRESETS = [(name, preset) for name, net in NETWORKS.items() for preset in net.preset_names]


@pytest.mark.parametrize("network, preset", PRESETS)
def test_presets_fire_exactly_as_fastcpg(harness, network, preset):
    net = NETWORKS[network]
    p = net.preset(preset)
    r = net.reversibilities(p.r_by_group)
    expected, cpg = python_run(net.topology, r, p.potentials, 2000)
    fired, state = c_run(harness, net.topology, r, p.potentials, 2000)
    assert fired == expected
    assert_same_state(cpg, state)
    assert all("1" in f for f in fired)  # a live gait, not a trivially silent one


def test_hexapod_transition_schedule_fires_exactly_as_fastcpg(harness):
    """The wave switched to 3/1, 1/1, back to 5/1, with extensor changes too, r given every update."""
    net = NETWORKS["hexapod"]
    p = net.preset("wave")
    schedule = {1: (5, 1), 201: (3, 1), 401: (1, 1), 601: (5, 1), 801: (4, 2), 1001: (2, 3), 1201: (5, 1)}
    transitions = {}
    current = (5, 1)
    for k in range(1, 1401):
        current = schedule.get(k, current)
        transitions[k] = net.reversibilities({"flexor": current[0], "extensor": current[1]})
    r = net.reversibilities(p.r_by_group)
    expected, cpg = python_run(net.topology, r, p.potentials, 1400, transitions)
    fired, state = c_run(harness, net.topology, r, p.potentials, 1400, transitions)
    assert fired == expected
    assert_same_state(cpg, state)
    assert len(set(fired[201:400])) > 1 and len(set(fired[401:600])) > 1


def test_paper_obb_fires_exactly_as_fastcpg_and_the_exact_core(harness):
    """The OBB of the paper: r = 3, 12, M = 0.66, 0.34, 1000 updates (plus the fig. 3 switch to r_i = 9)."""
    expected, cpg = python_run(OBB, (3, 12), [(0.66, 0.34)], 1000)
    fired, state = c_run(harness, OBB, (3, 12), [(0.66, 0.34)], 1000)
    assert fired == expected
    assert_same_state(cpg, state)
    exact = ExactCpg(OBB, (3, 12), [(0.66, 0.34)])
    assert fired == [bits(exact.v)] + [bits(exact.step()) for _ in range(1000)]
    counts = [sum(f[n] == "1" for f in fired) for n in range(2)]
    assert counts == [sum(f[n] == "1" for f in expected) for n in range(2)]
    switch = {k: (9, 12) for k in range(300, 1001)}
    expected, cpg = python_run(OBB, (3, 12), [(0.66, 0.34)], 1000, switch)
    fired, state = c_run(harness, OBB, (3, 12), [(0.66, 0.34)], 1000, switch)
    assert fired == expected
    assert_same_state(cpg, state)


@pytest.mark.parametrize("seed", range(6))
def test_random_networks_fire_exactly_as_fastcpg(harness, seed):
    """Random ladders with random reversibilities, decimal start potentials and transitions."""
    rng = random.Random(seed)
    n = rng.randint(2, 10)
    names = tuple(f"N{i}" for i in range(n))
    edges = [(i, i + 1) for i in range(n - 1)]
    candidates = [(a, b) for a in range(n) for b in range(a + 2, n)]
    edges += rng.sample(candidates, min(len(candidates), rng.randint(0, 6)))
    topology = Topology(names, tuple(edges))
    r = tuple(rng.randint(1, 15) for _ in names)
    potentials = []
    for _ in edges:
        m = Fraction(rng.randint(0, 100), 100)
        potentials.append((m, 1 - m) if rng.random() < 0.8 else (m, Fraction(rng.randint(0, 100), 100)))
    potentials = [(float(a), float(b)) for a, b in potentials]
    transitions = {k: tuple(rng.randint(1, 15) for _ in names) for k in rng.sample(range(1, 501), 5)}
    expected, cpg = python_run(topology, r, potentials, 500, transitions)
    fired, state = c_run(harness, topology, r, potentials, 500, transitions)
    assert fired == expected
    assert_same_state(cpg, state)


def test_edge_parameters_equal_edgeparams_derive(harness):
    pairs = [(a, b) for a in (1, 2, 3, 5, 9, 10, 12, 99, 100, 463, 1000, 98765) for b in (1, 3, 7, 12, 100, 999, 2**31 - 1)]
    out = harness([f"params {a} {b}" for a, b in pairs])
    for (a, b), line in zip(pairs, out):
        p = EdgeParams.derive(a, b)
        rp, f, *values = line.split()
        assert (int(rp), int(f)) == (p.r_prime, p.f)
        assert [float(x) for x in values] == [float(p.theta_a), float(p.theta_b), float(p.w_ab), float(p.w_ba)]


def test_update_times_follow_the_fmu_rule(harness):
    """Updates inside (t, t + h]: last_update_within with its 1e-9 tolerance, cases near an instant."""
    rng = random.Random(1)
    cases = []
    for period in (0.1, 1.0, 0.3, 1e-3):
        for start in (0.0, 0.25, -3.0):
            t = start
            for _ in range(40):
                h = rng.choice([period, period / 3, period * 2.5, 0.01, 0.0, period * (1 - 1e-12), period * 7])
                cases.append((start, period, t, h))
                t += h
    lines = network_lines(OBB, (3, 12), [(0.66, 0.34)])
    lines += [f"last {t + h - start!r} {period!r}" for start, period, t, h in cases]
    out = harness(lines)[3:]
    assert [int(x) for x in out] == [last_update_within(t + h - start, period) for start, period, t, h in cases]
    # do_step performs exactly the updates due and keeps the counter of them
    k, lines = 0, network_lines(OBB, (3, 12), [(0.66, 0.34)])
    expected = []
    for start, period, t, h in cases[:40]:  # one start time and period, t advancing
        due = max(0, last_update_within(t + h - start, period) - k)
        k += due
        expected.append(due)
        lines.append(f"dostep {start!r} {period!r} {t!r} {h!r} -")
    done = [int(line.split()[0]) for line in harness(lines)[3:]]
    assert done == expected and sum(done) > 0


def test_refusals_name_the_value_and_keep_the_state(harness):
    net = NETWORKS["hexapod"]
    p = net.preset("wave")
    r = net.reversibilities(p.r_by_group)
    bad = list(r)
    bad[3] = 0
    lines = network_lines(net.topology, r, p.potentials) + ["run 7", "state",
                                                           f"step {' '.join(map(str, bad))}", "state",
                                                           "dostep 0 0.1 0.7 0.1 " + " ".join(map(str, bad)), "state",
                                                           "dostep 0 0.1 0.7 nan -", "dostep 0 0.1 0.7 -1 -", "state",
                                                           "period 0", "period nan", "period -0.5", "period 0.1"]
    out = harness(lines)
    before = out[4]
    assert out[5] == f"error r_{net.topology.neurons[3]} = 0: a reversibility must be >= 1"
    assert out[6] == before
    assert out[7] == out[5] and out[8] == before
    assert out[9] == "error step size h = nan: must be finite and >= 0"
    assert out[10] == "error step size h = -1.0: must be finite and >= 0"
    assert out[11] == before
    for line, value in zip(out[12:15], (0.0, math.nan, -0.5)):
        with pytest.raises(ValueError) as error:
            check_update_period(value)
        assert line == f"error {error.value}"
    assert out[15] == "ok"
    # a non-finite start potential is named
    lines = ["names i j", "topology 2 1 0 1", "init 3 12 nan 0.34", "init 3 12 0.66 inf", "init 0 12 0.66 0.34"]
    assert harness(lines)[2:] == ["error M_i_start = nan: must be a finite number",
                                  "error M_j_start = inf: must be a finite number",
                                  "error r_i = 0: a reversibility must be >= 1"]


def check_start_line(topology, r, potentials, what) -> str:
    values = " ".join(f"{Fraction(x).numerator}/{Fraction(x).denominator}" for pair in potentials for x in pair)
    return f"checkstart {' '.join(map(str, r))} {values} {what}"


@pytest.mark.parametrize("network", NETWORKS)
def test_start_check_equals_network_check_start(harness, network):
    """Every preset under every (r_flexor, r_extensor) in 1..6 x 1..3: the same orbit, or the
    same refusal naming the neuron that never fires."""
    net = NETWORKS[network]
    cases, lines = [], [f"names {' '.join(net.topology.neurons)}",
                        f"topology {len(net.topology.neurons)} {len(net.topology.edges)} "
                        + " ".join(f"{a} {b}" for a, b in net.topology.edges)]
    for name in net.preset_names:
        preset = net.preset(name)
        for rf in range(1, 7):
            for re in range(1, 4):
                r = net.reversibilities({"flexor": rf, "extensor": re})
                what = f"preset {name!r} with r_flexor = {rf}, r_extensor = {re}"
                cases.append((r, preset.potentials, what))
                lines.append(check_start_line(net.topology, r, preset.potentials, what))
    out = harness(lines)[2:]
    refused = 0
    for (r, potentials, what), line in zip(cases, out):
        try:
            orbit = net.check_start(r, potentials, what)
        except ValueError as error:
            refused += 1
            message = str(error).removeprefix(f"{net.path}: ")
            assert line.startswith(f"error {message} ("), (line, message)
            continue
        assert line == f"ok {orbit.transient} {orbit.period} {' '.join(map(str, orbit.fired))}"
    assert refused > 0 and refused < len(cases)  # both outcomes are exercised


def test_start_check_of_obb_and_random_networks(harness):
    rng = random.Random(7)
    lines, cases = ["names i j", "topology 2 1 0 1"], []
    for _ in range(60):
        r = (rng.randint(1, 20), rng.randint(1, 20))
        m = Fraction(rng.randint(0, 100), 100)
        pair = (m, 1 - m) if rng.random() < 0.7 else (m, Fraction(rng.randint(0, 100), 100))
        cases.append((r, [pair]))
        lines.append(check_start_line(OBB, r, [pair], "start state"))
    out = harness(lines)[2:]
    outcomes = set()
    for (r, potentials), line in zip(cases, out):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                orbit = periodic_orbit(OBB, r, potentials)
            except ValueError as error:
                assert line.startswith(f"error {error}")
                continue
        never = [n for n, count in enumerate(orbit.fired) if count == 0]
        if never:
            outcomes.add("never")
            assert line == (f"error start state: neuron {OBB.neurons[never[0]]} never fires: after {orbit.transient} "
                            f"updates the network repeats a cycle of {orbit.period} without it (deadlock or starvation)"
                            f" ({orbit.transient} {orbit.period} {never[0]})")
        else:
            outcomes.add("ok")
            assert line == f"ok {orbit.transient} {orbit.period} {' '.join(map(str, orbit.fired))}"
    assert outcomes == {"ok", "never"}


# -- the legs ------------------------------------------------------------------------------
PARAMS = load_leg_params(LEG_PARAMS)


def params_line(params: LegParams, start_time: float = 0.0) -> str:
    return "legs_init " + " ".join(repr(getattr(params, name)) for name in UNITS) + f" {start_time!r}"


def test_matrix_exponential_equals_expm(harness):
    rng = np.random.default_rng(3)
    matrices = [rng.normal(scale=s, size=(n, n)) for n, s in ((2, 0.1), (3, 1.0), (5, 4.0), (7, 20.0), (7, 0.01))]
    out = harness([f"expm {len(m)} " + " ".join(repr(float(x)) for x in m.ravel()) for m in matrices])
    for m, line in zip(matrices, out):
        expected = _expm(m)
        got = np.array([float(x) for x in line.split()]).reshape(m.shape)
        assert np.max(np.abs(got - expected)) <= 1e-12 * max(1.0, np.max(np.abs(expected)))


@pytest.mark.parametrize("changes", [{}, {"internal_step": 0.0005}, {"stiffness": 4e-5, "neutral_angle": 0.1},
                                     {"inertia": 1e-8, "activation_time_constant": 0.002}])
def test_discretisation_equals_discretise(harness, changes):
    params = PARAMS.replace(**changes)
    out = harness([params_line(params), "legs_discretise"])
    assert out[0] == "ok"
    values = np.array([float(x) for x in out[1].split()])
    phi, gamma = discretise(params)
    assert np.max(np.abs(values[:16] - phi.ravel())) <= 1e-13
    assert np.max(np.abs(values[16:] - gamma.ravel())) <= 1e-13


def gait_commands(network: str, preset: str, updates: int, transitions=None):
    """(updates, 12) command rows, flexors then extensors in COMMANDS order, from the CPG's firing."""
    net = NETWORKS[network]
    p = net.preset(preset)
    r = net.reversibilities(p.r_by_group)
    cpg = FastCpg(net.topology, r, p.potentials)
    rows = []
    for k in range(updates):
        if k:
            cpg.step((transitions or {}).get(k))
        swing, stance = net.leg_arrays(np.array([cpg.v]))
        rows.append(np.concatenate([swing[0], stance[0]]).astype(float))
    return np.array(rows)


def python_drive(model: LegModel, rows, hold, h):
    """LegModel's outputs after every step of h, each row held `hold` s (as the harness drives)."""
    per_hold = round(hold / h)
    t0 = model.time
    out = []
    for k, row in enumerate(rows):
        commands = dict(zip(COMMANDS, (float(x) for x in row)))
        for j in range(per_hold):
            model.step(t0 + (k * per_hold + j) * h, h, commands)
            out.append([model.outputs()[name] for name in OUTPUTS])
    return np.array(out)


def c_drive(harness, params, start_time, rows, hold, h):
    lines = [params_line(params, start_time), f"legs_drive {hold!r} {h!r} {len(rows)}"]
    lines += [" ".join(repr(float(x)) for x in row) for row in rows]
    out = harness(lines)
    assert out[0] == "ok"
    return np.array([[float(x) for x in line.split()] for line in out[1:]])


LEG_RUNS = {
    # name: (rows, hold, comm step, start time, parameter changes, do the stops act)
    "wave, internal step": (lambda: gait_commands("hexapod", "wave", 40), 0.1, 0.001, 0.0, {}, True),
    "transitions, comm step 0.01": (lambda: gait_commands("hexapod", "wave", 60, {20: (3,) * 6 + (1,) * 6,
                                                                                   40: (1,) * 12}),
                                    0.1, 0.01, 0.0, {}, True),
    "tripod, start 2.5 s, comm step 0.005": (lambda: gait_commands("hexapod", "tripod", 40), 0.1, 0.005, 2.5, {}, True),
    "quadruped walk, stiff legs": (lambda: np.hstack([gait_commands("quadruped", "walk", 40)[:, [0, 1, 2, 3, 0, 1]],
                                                      gait_commands("quadruped", "walk", 40)[:, [4, 5, 6, 7, 4, 5]]]),
                                   0.1, 0.002, 0.0,
                                   {"stiffness": 4e-5, "neutral_angle": 0.05, "angle_min": -0.2, "angle_max": 0.3}, True),
    "graded commands": (lambda: np.random.default_rng(5).uniform(0, 1, size=(200, 12)) ** 2, 0.02, 0.001, 0.0, {}, False),
}


@pytest.mark.parametrize("run", LEG_RUNS)
def test_legs_follow_legmodel(harness, run):
    make_rows, hold, h, start, changes, stops = LEG_RUNS[run]
    rows = make_rows()
    params = PARAMS.replace(**changes)
    expected = python_drive(LegModel(params, start), rows, hold, h)
    got = c_drive(harness, params, start, rows, hold, h)
    assert got.shape == expected.shape and len(got) * round(h / params.internal_step) >= 2000  # internal steps
    np.testing.assert_array_equal(got[:, 6:12], expected[:, 6:12])  # contacts: exact
    deviation = np.max(np.abs(got - expected))
    assert deviation <= LEG_TOLERANCE, f"{run}: largest deviation {deviation:.3g}"
    angles = expected[:, :6]
    assert stops == (np.any(angles <= params.angle_min) and np.any(angles >= params.angle_max))  # the stops act
    assert expected[-1, 13] != 0.0  # the body moved


def test_leg_refusals_give_the_python_message_and_keep_the_state(harness):
    zero = [0.0] * 12
    on = [1.0] * 6 + [0.0] * 6

    def step_line(t, h, u):
        return f"legs_step {t!r} {h!r} " + " ".join(repr(x) for x in u)

    attempts = [
        (0.01, 0.01, [math.nan] + zero[1:]),
        (0.01, 0.01, zero[:7] + [1.5] + zero[8:]),
        (0.01, 0.01, zero[:11] + [-0.0001]),
        (0.01, 0.01, zero[:3] + [math.inf] + zero[4:]),
        (0.01, 0.0015, on),
        (0.01, 0.0, on),
        (0.01, -0.01, on),
        (0.01, math.nan, on),
        (0.02, 0.01, on),
        (0.0, 0.01, on),
    ]
    lines = [params_line(PARAMS), step_line(0.0, 0.01, on), "legs_state"]
    for t, h, u in attempts:
        lines += [step_line(t, h, u), "legs_state"]
    lines.append(step_line(0.01, 0.01, on))
    out = harness(lines)
    model = LegModel(PARAMS)
    model.step(0.0, 0.01, dict(zip(COMMANDS, on)))
    state = out[2]
    for i, (t, h, u) in enumerate(attempts):
        with pytest.raises(ValueError) as error:
            model.step(t, h, dict(zip(COMMANDS, u)))
        assert out[3 + 2 * i] == f"error {error.value}"
        assert out[4 + 2 * i] == state
    model.step(0.01, 0.01, dict(zip(COMMANDS, on)))
    final = np.array([float(x) for x in out[-1].split()])
    assert np.max(np.abs(final - [model.outputs()[name] for name in OUTPUTS])) <= 1e-12


@pytest.mark.parametrize("com_x, ever_stable", [(0.0, True), (0.012, True), (-0.03, False), (0.05, False)])
def test_stability_margin_equals_stability_py_bit_for_bit(harness, com_x, ever_stable):
    """Every stance set (none, one foot, two, collinear, a polygon with the centre of mass in
    or out) at random and at equal angles: the C margin has the Python's bits."""
    params = PARAMS.replace(com_x=com_x)
    rng = np.random.default_rng(11)
    angles = [[params.neutral_angle] * 6, [0.3] * 6, [-0.4] * 3 + [0.2] * 3]
    angles += rng.uniform(params.angle_min - 0.2, params.angle_max + 0.2, size=(6, 6)).tolist()
    cases = [(a, [(bits >> leg) & 1 for leg in range(6)]) for a in angles for bits in range(64)]
    lines = [params_line(params)] + ["legs_margin " + " ".join(map(repr, a)) + " " + " ".join(map(str, s))
                                     for a, s in cases]
    out = harness(lines)
    assert out[0] == "ok"
    expected = [stability.stability_margin(params, LEGS, a, [bool(x) for x in s]) for a, s in cases]
    assert [float(x) for x in out[1:]] == expected
    assert min(expected) < 0 and (max(expected) > 0) == ever_stable  # beyond the feet (30 mm, 50 mm): never


def test_leg_parameter_checks_give_the_python_message(harness):
    bad = {name: [math.nan, math.inf, -1.0, 0.0] for name in UNITS}
    bad["command_threshold"] += [1.0, 1.5]
    cases = [(i, name, value) for i, name in enumerate(UNITS) for value in bad[name]]
    lines = [f"legs_param {i} {value!r}" for i, name, value in cases]
    orders = [{"angle_min": 0.1}, {"angle_max": -0.1}, {"neutral_angle": 0.5}, {"neutral_angle": -0.6},
              {"hip_x_front": 0.0}, {"hip_x_hind": 0.0}, {"hip_x_middle": 0.02}]
    for change in orders:
        values = PARAMS.as_dict() | change
        lines.append("legs_init " + " ".join(repr(values[name]) for name in UNITS) + " 0.0")
    lines += [params_line(PARAMS, math.nan), params_line(PARAMS, -7.25)]
    out = harness(lines)
    for (i, name, value), line in zip(cases, out):
        try:
            check_parameter(name, value)
        except ValueError as error:
            assert line == f"error {error}"
        else:
            assert line == "ok"
    for change, line in zip(orders, out[len(cases):]):
        with pytest.raises(ValueError) as error:
            LegParams(**(PARAMS.as_dict() | change))
        assert line == f"error {error.value}"
    with pytest.raises(ValueError) as error:
        LegModel(PARAMS, math.nan)
    assert out[-2] == f"error {error.value}"
    assert out[-1] == "ok"


def test_repr_of_doubles_equals_python(harness):
    rng = random.Random(11)
    values = [0.1, 0.66, 1e-5, 1e-4, 1e16, 1e15, 123456789.0, 2.0, -0.0, 0.0, 5e-324, 1.7976931348623157e308,
              math.pi, -math.e, 1 / 3, 0.015, 1.5e-9, math.inf, -math.inf]
    values += [rng.uniform(-1, 1) * 10 ** rng.randint(-30, 30) for _ in range(300)]
    out = harness([f"repr {x!r}" for x in values])
    assert out == [repr(x) for x in values]


def test_the_leg_tables_refuse_a_legs_core_of_other_sizes(tmp_path, monkeypatch):
    """legs_tables.h is written from core.legs: a seventh leg there and legs_core.c no longer compiles."""
    from obbcpg.core import legs

    monkeypatch.setattr(legs, "LEGS", legs.LEGS + ("R4",))
    (tmp_path / "legs_tables.h").write_text(legs_tables())
    done = subprocess.run(["gcc", "-std=c99", "-fsyntax-only", f"-I{tmp_path}", f"-I{C_MODELS}", f"-I{C_WRAPPERS}",
                           str(C_MODELS / "legs_core.c")], capture_output=True, text=True)
    assert done.returncode != 0 and "legs_core.h's sizes are not those of obbcpg.core.legs" in done.stderr
