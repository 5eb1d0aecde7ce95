"""The benchmarks run (smoke sizes) and their traces-identical checks hold, and can fail.
No timing is asserted: speed is measured by `make bench`, not tested."""

import subprocess
import sys

import numpy as np
import pytest

from conftest import BUILT, REPO  # noqa: E402

sys.path.insert(0, str(REPO / "bench"))

import cmaster  # noqa: E402
import monolithic  # noqa: E402
import run as bench  # noqa: E402
import scaling  # noqa: E402
from obbcpg.core.exact import ExactCpg  # noqa: E402
from obbcpg.cosim.master import run_scenario  # noqa: E402
from obbcpg.cosim.ssp import export_ssp, simulate_exported  # noqa: E402


def test_smoke_run_writes_the_table(fmus, tmp_path):
    out = tmp_path / "results.md"
    done = subprocess.run([sys.executable, str(REPO / "bench" / "run.py"), "--smoke", "--no-build", "--fmus", str(BUILT),
                           "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    for row in ("simulate_ssp / ours", "ours / monolithic", "growth exponent", "legs doStep", "master's own work",
                "numpy", "pythonfmu", "libcosim / ours", "runs per second, 2 workers / 1", "overhead per run",
                "| LegDynamics |", "our master, native FMI3", "simulate_ssp, native FMI 2",
                "MujocoHexapod, python (20 MuJoCo steps of 0.5 ms)", "mujoco_transitions, our master",
                "ours (C kernel) / C master, per step", "whole run, ours / C master", "runs per second per core"):
        assert row in text, row


@pytest.fixture(scope="module")
def short(fmus, tmp_path_factory):
    return bench.scenario_for(0.6, tmp_path_factory.mktemp("bench"), BUILT)


def test_monolithic_loop_equals_the_cosimulation_and_the_check_sees_a_shift(short):
    mono = monolithic.run(short)
    assert monolithic.differences(mono, run_scenario(short, algorithm="jacobi", initial_exchange=False, log=None)) == []
    # Gauss-Seidel passes each command one step earlier: the legs move differently, the CPG does not.
    shifted = monolithic.differences(mono, run_scenario(short, algorithm="gauss-seidel", log=None))
    assert "legs.angle_L1" in shifted and not any(name.startswith("cpg.") for name in shifted)


def test_fmpy_check_is_bit_exact(short, tmp_path):
    result = run_scenario(short, algorithm="jacobi", initial_exchange=False, log=None)
    theirs = simulate_exported(short, export_ssp(short, tmp_path / "short.ssp"))
    bench.check_same_as_fmpy(short, result, theirs)
    theirs["legs.body_position"][7] = np.nextafter(theirs["legs.body_position"][7], 1.0)  # one ulp off
    with pytest.raises(bench.CheckFailed, match="legs.body_position"):
        bench.check_same_as_fmpy(short, result, theirs)


def test_libcosim_check_sees_another_semantics(short, tmp_path, monkeypatch):
    """libcosim equals our Jacobi with initial exchange (the smoke run above); against our Jacobi
    without it the check fails."""
    real = bench.Master
    monkeypatch.setattr(bench, "Master", lambda scenario, algorithm, initial, log: real(scenario, algorithm, False, log=log))
    with pytest.raises(bench.CheckFailed, match="libcosim differs from our Jacobi runner in legs."):
        bench.libcosim_vs_ours(short, tmp_path)


@pytest.mark.parametrize("legs, r_flexor", [(4, 1), (6, 5), (10, 3)])
def test_ring_networks_start_without_deadlock(legs, r_flexor):
    topology, r, potentials = scaling.ring_network(legs, r_flexor, 1)
    cpg = ExactCpg(topology, r, potentials)
    fired = np.zeros(len(topology.neurons), dtype=int)
    for _ in range(4 * (r_flexor + 1)):
        fired += cpg.step()
    assert fired.min() > 0  # every neuron fires within a few periods


def test_ring_network_refuses_odd_sizes():
    with pytest.raises(ValueError, match="legs = 5"):
        scaling.ring_network(5)


@pytest.mark.parametrize("flavour", ["native-fmi2", "native-fmi3"])
def test_the_c_master_gives_our_trace_per_semantics_and_not_the_others(native_build, tmp_path, flavour):
    scenario = bench.scenario_for(0.6, tmp_path, BUILT, flavour)
    binary = cmaster.build(tmp_path)
    runs = {semantics: run_scenario(scenario, *semantics, log=None).values
            for semantics in (("gauss-seidel", True), ("jacobi", True), ("jacobi", False))}
    for semantics, ours in runs.items():
        rows = cmaster.run(binary, scenario, *semantics)["rows"]
        assert np.array_equal(rows, ours), semantics
        assert all(not np.array_equal(rows, other) for s, other in runs.items() if s != semantics), semantics
