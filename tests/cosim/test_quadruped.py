"""QuadrupedCpg.fmu, built from models/quadruped.toml alone, walks and trots in co-simulation
exactly as the network core does."""

from fractions import Fraction

from conftest import SCENARIOS
from obbcpg.analysis.gaitrun import run_gait
from obbcpg.analysis.segments import segment_reports
from obbcpg.core.network import load
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario
from obbcpg.paths import MODELS


def test_walk_then_trot_through_the_fmu_equals_the_network_core(fmus):
    reports = segment_reports(run_scenario(load_scenario(SCENARIOS / "quadruped_walk_trot.toml"), log=None))
    walk, trot = (r.gait for r in reports)
    assert reports[1].first_update == 81  # the command at 8 s is in force from update 81 (t = 8.1 s)
    assert (walk.period, set(walk.duty.values()), walk.min_stance) == (4, {Fraction(3, 4)}, 3)
    assert walk.swing_groups == (("LH",), ("LF",), ("RH",), ("RF",))
    assert (trot.period, set(trot.duty.values()), trot.min_stance) == (2, {Fraction(1, 2)}, 2)
    assert {frozenset(g) for g in trot.swing_groups} == {frozenset({"LF", "RH"}), frozenset({"RF", "LH"})}
    core = run_gait(load(MODELS / "quadruped.toml"), "walk", ["81:1/1"], 160)
    for through_fmu, alone in zip((walk, trot), (s.metrics for s in core.segments)):
        for field in ("period", "duty", "phase", "swing_groups", "min_stance", "convergence", "silent"):
            assert getattr(through_fmu, field) == getattr(alone, field), field
