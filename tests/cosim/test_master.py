"""The co-simulation runner against independent paths: fmpy's SSP master, the network core,
the leg model driven directly; failures mid-run and Ctrl-C leave nothing behind."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from obbcpg.analysis import paper
from obbcpg.core import network
from obbcpg.cosim.master import CoSimulationError, run_scenario
from obbcpg.analysis.segments import segment_reports, transition_update
from obbcpg.cosim.scenario import load_scenario
from obbcpg.core.simulate import simulate
from obbcpg.cosim.ssp import export_ssp, simulate_exported

from conftest import BUILT, REPO, SCENARIOS  # noqa: E402
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


def need(fmus, name: str) -> Path:
    """The FMU the session fixture built (a missing one is a failure, never a skip)."""
    assert name in fmus, f"{name}.fmu was not built"
    return fmus[name]


def scenario_file(tmp_path: Path, name: str, text: str) -> Path:
    """A scenario in tmp_path (its FMUs named by model: the session's build)."""
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def short_transitions(tmp_path: Path, stop: float = 6.0) -> Path:
    """hexapod_transitions compressed to `stop` s: the same three gaits, a third each."""
    text = (SCENARIOS / "hexapod_transitions.toml").read_text()
    text = text.replace("stop = 60.0", f"stop = {stop!r}")
    text = text.replace("time = 20.0", f"time = {stop / 3!r}").replace("time = 40.0", f"time = {2 * stop / 3!r}")
    return scenario_file(tmp_path, "short_transitions", text)


# -- fmpy's SSP master, sample for sample ----------------------------------------------------
def assert_same_as_fmpy(scenario, ssp: Path) -> None:
    ours = run_scenario(scenario, algorithm="jacobi", initial_exchange=False, log=None)
    theirs = simulate_exported(scenario, ssp)
    # fmpy's row n holds the values after the step from t_n, ours row n+1 (ours has the start as row 0);
    # its time is a running sum, which here adds one step past stop: compare the steps both made.
    n = scenario.steps
    assert len(theirs) >= n
    np.testing.assert_allclose(theirs["time"][:n], ours.times()[:n], rtol=0, atol=1e-9)
    for name in ours.names:
        assert np.array_equal(np.asarray(theirs[name][:n], dtype=float), ours.column(name)[1:n + 1]), name


def test_jacobi_equals_fmpy_simulate_ssp_for_paper_fig3(fmus, tmp_path):
    scenario = load_scenario(SCENARIOS / "paper_fig3.toml")
    assert_same_as_fmpy(scenario, export_ssp(scenario, tmp_path / "fig3.ssp"))


def test_jacobi_equals_fmpy_simulate_ssp_for_cpg_and_legs(fmus, tmp_path):
    need(fmus, "LegDynamics")
    scenario = load_scenario(short_transitions(tmp_path))
    assert_same_as_fmpy(scenario, export_ssp(scenario, tmp_path / "walk.ssp"))


def test_initial_exchange_is_what_tells_our_jacobi_from_fmpys(fmus, tmp_path):
    """The comparison above can fail: with the outputs of initialisation passed on (our default),
    the first step differs from fmpy's, which starts every connected input at 0."""
    need(fmus, "LegDynamics")
    scenario = load_scenario(short_transitions(tmp_path))
    ours = run_scenario(scenario, algorithm="jacobi", log=None)
    theirs = simulate_exported(scenario, export_ssp(scenario, tmp_path / "walk.ssp"))
    assert not np.array_equal(theirs["legs.angle_L3"][: scenario.steps], ours.column("legs.angle_L3")[1:])


# -- the network core and the leg model ------------------------------------------------------
def core_trace(preset: str, updates: int, transitions: dict[int, dict[str, int]]):
    net = network.load(REPO / "models" / "hexapod.toml")
    start = net.preset(preset)
    trace = simulate(net.topology, net.reversibilities(start.r_by_group), start.potentials, updates,
                     {k: net.reversibilities(r) for k, r in transitions.items()})
    swing, stance = net.leg_arrays(trace.v)
    order = [net.legs.index(leg) for leg in LEGS]
    return swing[:, order].astype(float), stance[:, order].astype(float)


def test_obb_outputs_equal_the_exact_core_of_fig3(fmus):
    """paper_fig3 commands (3, 3) at 40 s with 3 s per update: in force from update 14, as in
    obbcpg.analysis.paper (Table 2's state there); every output at every update equals the exact core."""
    scenario = load_scenario(SCENARIOS / "paper_fig3.toml")
    result = run_scenario(scenario, log=None)
    assert transition_update(40.0, 3.0) == paper.TRANSITION_UPDATE
    trace = paper.fig3_trace(40)
    rows = np.arange(0, 121, 3)  # t = 3 k
    assert np.array_equal(result.column("obb.v_i")[rows], trace.v[:, 0].astype(float))
    assert np.array_equal(result.column("obb.v_j")[rows], trace.v[:, 1].astype(float))
    np.testing.assert_allclose(result.column("obb.M_i")[rows], trace.M[:, 0, 0], atol=1e-12)
    assert result.column("obb.M_i")[42] == pytest.approx(0.24) and result.column("obb.M_j")[42] == pytest.approx(0.76)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_cpg_outputs_equal_the_network_core_for_the_same_schedule(fmus, tmp_path, algorithm):
    need(fmus, "LegDynamics")
    scenario = load_scenario(short_transitions(tmp_path))
    result = run_scenario(scenario, algorithm=algorithm, log=None)
    period = 0.1
    schedule = {transition_update(2.0, period): {"flexor": 3, "extensor": 1},
                transition_update(4.0, period): {"flexor": 1, "extensor": 1}}
    swing, stance = core_trace("wave", 60, schedule)
    rows = np.arange(0, 601, 10)  # t = k * 0.1 s
    for i, leg in enumerate(LEGS):
        assert np.array_equal(result.column(f"cpg.flexor_{leg}")[rows], swing[:, i]), leg
        assert np.array_equal(result.column(f"cpg.extensor_{leg}")[rows], stance[:, i]), leg
    # The same check with the transitions one update late fails: it can tell.
    late = {k + 1: r for k, r in schedule.items()}
    late_swing, _ = core_trace("wave", 60, late)
    assert not np.array_equal(np.column_stack([result.column(f"cpg.flexor_{leg}")[rows] for leg in LEGS]), late_swing)


def drive_legs_directly(swing, stance, steps: int, h: float, period: float, update_of_step):
    """The leg model stepped by hand: over [n h, (n+1) h) the commands of update update_of_step(n)."""
    from obbcpg.core.legs import LegModel, load_leg_params

    model = LegModel(load_leg_params(REPO / "models" / "legs.toml"))
    out = [model.outputs()]
    for n in range(steps):
        k = update_of_step(n)
        commands = {f"flexor_{leg}": swing[k, i] for i, leg in enumerate(LEGS)}
        commands.update({f"extensor_{leg}": stance[k, i] for i, leg in enumerate(LEGS)})
        model.step(n * h, h, commands)
        out.append(model.outputs())
    return out


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_legs_equal_the_leg_model_driven_directly(fmus, tmp_path, algorithm):
    """Gauss-Seidel passes the CPG's output at t_n+1 to the step from t_n; Jacobi the one at t_n
    (one communication step later). The legs in co-simulation match the leg model driven
    with those commands within 1e-9, and the other timing does not."""
    need(fmus, "LegDynamics")
    scenario = load_scenario(short_transitions(tmp_path))
    result = run_scenario(scenario, algorithm=algorithm, log=None)
    h, period, steps = scenario.step, 0.1, scenario.steps
    swing, stance = core_trace("wave", 61, {transition_update(2.0, period): {"flexor": 3, "extensor": 1},
                                            transition_update(4.0, period): {"flexor": 1, "extensor": 1}})
    seidel = lambda n: int(np.floor((n + 1) * h / period + 1e-9))  # noqa: E731
    jacobi = lambda n: int(np.floor(n * h / period + 1e-9))  # noqa: E731
    timing, other = (seidel, jacobi) if algorithm == "gauss-seidel" else (jacobi, seidel)
    direct = drive_legs_directly(swing, stance, steps, h, period, timing)
    for name in direct[0]:
        expected = np.array([row[name] for row in direct])
        np.testing.assert_allclose(result.column(f"legs.{name}"), expected, rtol=0, atol=1e-9, err_msg=name)
    wrong = drive_legs_directly(swing, stance, steps, h, period, other)
    assert np.abs(result.column("legs.angle_L1") - np.array([row["angle_L1"] for row in wrong])).max() > 1e-3


# -- the make-run scenario -------------------------------------------------------------------
def test_hexapod_transitions_speeds_up_from_gait_to_gait(fmus, tmp_path):
    need(fmus, "LegDynamics")
    from obbcpg.cli import main

    assert main(["run", str(SCENARIOS / "hexapod_transitions.toml"), "--out", str(tmp_path)]) == 0
    for name in ("hexapod_transitions.png", "hexapod_transitions_transitions.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG", name
    assert (tmp_path / "hexapod_transitions.csv").is_file()
    scenario = load_scenario(SCENARIOS / "hexapod_transitions.toml")
    result = run_scenario(scenario, log=None)
    reports = segment_reports(result)
    assert [str(next(iter(set(r.gait.duty.values())))) for r in reports] == ["5/6", "3/4", "1/2"]
    assert [r.gait.min_stance for r in reports] == [5, 4, 3]
    speeds = [r.mean_speed for r in reports]
    assert speeds[0] < speeds[1] < speeds[2]
    # static stability: never unstable; the least margin is the front-middle diagonal at the rear limit
    assert [round(r.min_margin, 9) for r in reports] == [0.000724711] * 3
    assert [r.unstable_time for r in reports] == [0.0] * 3


def test_csv_is_in_cross_check_style(fmus, tmp_path):
    scenario = load_scenario(SCENARIOS / "paper_fig3.toml")
    result = run_scenario(scenario, log=None)
    path = result.write_csv(tmp_path / "fig3.csv")
    rows = list(csv.reader(path.open()))
    assert rows[0][0] == "time" and "obb.v_i" in rows[0] and "obb.s_j" in rows[0]
    times = [float(r[0]) for r in rows[1:]]
    assert times == [float(n) for n in range(121)]
    s_j = [r[rows[0].index("obb.s_j")] for r in rows[1:]]
    assert set(s_j) == {"0", "1"} and s_j.index("1") == 40
    assert {r[rows[0].index("obb.r_j_eff")] for r in rows[1:]} == {"12", "3"}
    m_i = [float(r[rows[0].index("obb.M_i")]) for r in rows[1:]]
    assert np.array_equal(m_i, result.column("obb.M_i"))  # Reals read back exactly


# -- failures: an FMU refusing mid-run, Ctrl-C ------------------------------------------------
FAILING = """
description = "the wave, then an extensor reversibility of 1 - 1 = 0 commanded at 30 s"
connections = ["cpg.flexor_* -> legs.flexor_*", "cpg.extensor_* -> legs.extensor_*"]
[experiment]
stop = 40.0
step = 0.01
[instances.cpg]
fmu = "HexapodCpg"
parameters = { dr_flexor = 0, s_flexor = false }
[instances.legs]
fmu = "LegDynamics"
[[schedule]]
time = 30.0
set = { cpg.s_extensor = true, cpg.dr_extensor = -1 }
"""


def run_cli(args, tmp: Path, **kwargs):
    env = dict(os.environ, TMPDIR=str(tmp), TMP=str(tmp), TEMP=str(tmp))
    return subprocess.Popen([sys.executable, "-m", "obbcpg.cli", *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def test_failing_fmu_mid_run_exits_1_with_its_message_and_partial_results(fmus, tmp_path):
    need(fmus, "LegDynamics")
    path = scenario_file(tmp_path, "failing", FAILING)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = tmp_path / "out"
    proc = run_cli(["run", str(path), "--out", str(out)], tmp)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 1, stderr
    assert "effective r_extensor = 0" in stderr and "[cpg] error:" in stderr  # the FMU's own words
    assert "Traceback" not in stderr
    rows = list(csv.reader((out / "failing.csv").open()))
    last = float(rows[-1][0])
    # The command is in force from update 301 (t = 30.1 s): the step to it is refused.
    assert last == pytest.approx(30.09)
    assert os.listdir(tmp) == []
    # The rows written are those of a run that does not fail.
    good = scenario_file(tmp_path, "good", FAILING.replace("stop = 40.0", "stop = 30.09"))
    good_result = run_scenario(load_scenario(good), log=None)
    assert np.array_equal(np.array(rows[1:], dtype=float)[:, 1:], good_result.values)


def test_failure_is_raised_with_the_rows_so_far(fmus, tmp_path):
    text = FAILING.replace('connections = ["cpg.flexor_* -> legs.flexor_*", "cpg.extensor_* -> legs.extensor_*"]', "")
    text = text.replace('[instances.legs]\nfmu = "LegDynamics"\n', "")
    scenario = load_scenario(scenario_file(tmp_path, "cpg_fails", text))
    messages = []
    with pytest.raises(CoSimulationError, match=r"cpg: fmi2DoStep in the step from t = 30.09 s returned discard: "
                                                r"HexapodCpg 'cpg': effective r_extensor = 0") as failure:
        run_scenario(scenario, log=lambda *m: messages.append(m))
    assert failure.value.result.rows == 3010 and failure.value.result.times()[-1] == pytest.approx(30.09)
    assert messages and messages[-1][0] == "cpg" and messages[-1][1] == "error"


@pytest.mark.parametrize("delay", [0.0, 0.5], ids=["while loading", "while stepping"])
def test_ctrl_c_frees_the_fmus_and_removes_their_folders(fmus, tmp_path, delay):
    need(fmus, "LegDynamics")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = run_cli(["run", str(SCENARIOS / "hexapod_transitions.toml"), "--out", str(tmp_path / "out")], tmp)
    deadline = time.monotonic() + 120
    while not any(p.name.startswith("obbcpg-") for p in tmp.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(delay)  # 0: the FMUs are being extracted and initialised; 0.5 s: they are stepping
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert os.listdir(tmp) == []
