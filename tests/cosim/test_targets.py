"""Gait changes a user writes as the reversibility they mean (`cpg.r_flexor = 3` in a schedule):
the scenario layer sends the FMU the paper's transition signal (s_X, dr_X) that puts it in
force; a scheduled dr_X that its s_X never lets act is refused."""

from pathlib import Path

import numpy as np
import pytest

from obbcpg.cli import main
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario
from obbcpg.sweep.spec import run_scenario_for

from conftest import BUILT, SCENARIOS

BASE = """
description = "hexapod CPG alone"
connections = []
[experiment]
stop = 3.0
step = 0.05
[instances.cpg]
fmu = "{build}/HexapodCpg.fmu"
parameters = {{ gait = "wave", r_flexor = 5, r_extensor = 1, update_period = 0.1, s_extensor = false, dr_extensor = 0 }}
{schedule}
[record]
variables = ["cpg.r_flexor_eff", "cpg.r_extensor_eff", "cpg.s_flexor", "cpg.dr_flexor"]
"""


def write(tmp_path: Path, schedule: str, text: str = BASE) -> Path:
    path = tmp_path / "targets.toml"
    path.write_text(text.format(build=BUILT, schedule=schedule))
    return path


def entry(time: float, values: str) -> str:
    return f"[[schedule]]\ntime = {time!r}\nset = {{ {values} }}\n"


def signal(change) -> dict:
    return {v.path: x for v, x in change.values}


def test_a_reversibility_asked_for_is_sent_as_the_papers_transition_signal(fmus, tmp_path):
    s = load_scenario(write(tmp_path, entry(1.0, "cpg.r_flexor = 3") + entry(2.0, "cpg.r_flexor = 1")))
    assert [signal(c) for c in s.schedule] == [{"cpg.s_flexor": True, "cpg.dr_flexor": -2},
                                               {"cpg.s_flexor": True, "cpg.dr_flexor": -4}]
    assert [[(v.path, x) for v, x in c.targets] for c in s.schedule] == [[("cpg.r_flexor", 3)], [("cpg.r_flexor", 1)]]
    # relative to the start value the scenario gives (not the FMU's default 5)
    text = BASE.replace("r_flexor = 5", "r_flexor = 4")
    assert signal(load_scenario(write(tmp_path, entry(1.0, "cpg.r_flexor = 1"), text)).schedule[0]) == \
        {"cpg.s_flexor": True, "cpg.dr_flexor": -3}


def test_the_reversibility_in_force_after_the_change_is_the_target(fmus, tmp_path):
    schedule = entry(1.0, "cpg.r_flexor = 3") + entry(2.0, "cpg.r_flexor = 5, cpg.r_extensor = 2")
    result = run_scenario(load_scenario(write(tmp_path, schedule)), log=None)
    t, flexor, extensor = result.times(), result.column("cpg.r_flexor_eff"), result.column("cpg.r_extensor_eff")
    # in force from the first update after the command: update 11 (t = 1.1 s), update 21 (t = 2.1 s)
    assert set(flexor[t < 1.1]) == {5} and set(flexor[(t >= 1.1) & (t < 2.1)]) == {3} and set(flexor[t >= 2.1]) == {5}
    assert set(extensor[t < 2.1]) == {1} and set(extensor[t >= 2.1]) == {2}
    assert np.array_equal(result.column("cpg.dr_flexor")[t >= 2.0], np.zeros(np.sum(t >= 2.0)))


def test_the_shipped_transitions_scenario_asks_for_reversibilities(fmus):
    text = (SCENARIOS / "hexapod_transitions.toml").read_text()
    assert "set = { cpg.r_flexor = 3 }" in text and "set = { cpg.r_flexor = 1 }" in text
    s = load_scenario(SCENARIOS / "hexapod_transitions.toml")
    assert [signal(c) for c in s.schedule] == [{"cpg.s_flexor": True, "cpg.dr_flexor": -2},
                                               {"cpg.s_flexor": True, "cpg.dr_flexor": -4}]


def test_a_sweep_of_the_start_reversibility_moves_the_signal_not_the_target(fmus, tmp_path):
    s = load_scenario(write(tmp_path, entry(1.0, "cpg.r_flexor = 1")))
    assert signal(run_scenario_for(s, {"cpg.r_flexor": 3}).schedule[0]) == {"cpg.s_flexor": True, "cpg.dr_flexor": -2}
    assert signal(run_scenario_for(s, {"cpg.update_period": 0.05}).schedule[0])["cpg.dr_flexor"] == -4


@pytest.mark.parametrize("schedule, message", [
    (entry(1.0, "cpg.r_flexor = 0"),
     "schedule[0].set.cpg.r_flexor = 0: cpg.r_flexor must be >= 1 (the FMU's declared limits)"),
    (entry(1.0, "cpg.r_flexor = 2.5"), "schedule[0].set.cpg.r_flexor = 2.5: cpg.r_flexor is Integer, give a whole number"),
    (entry(1.0, "cpg.r_flexor = 3, cpg.dr_flexor = -1"),
     "schedule[0].set.cpg.dr_flexor: cpg.dr_flexor is set twice at t = 1.0 s (also by schedule[0].set.cpg.r_flexor)"),
    (entry(1.0, "cpg.dr_flexor = -2"),
     "schedule[0].set.cpg.dr_flexor = -2: never in force: cpg.s_flexor is false from t = 1.0 s to the end of the run "
     "(in force: r_flexor + s_flexor * dr_flexor, eq. 3); set cpg.s_flexor = true too, or ask for the reversibility: "
     "cpg.r_flexor = 3"),
    (entry(1.0, "cpg.dr_flexor = -2") + entry(2.0, "cpg.dr_flexor = -4, cpg.s_flexor = true"),
     "schedule[0].set.cpg.dr_flexor = -2: never in force: cpg.s_flexor is false from t = 1.0 s to t = 2.0 s "
     "(in force: r_flexor + s_flexor * dr_flexor, eq. 3); set cpg.s_flexor = true too, or ask for the reversibility: "
     "cpg.r_flexor = 3"),
    (entry(0.5, "cpg.s_flexor = true") + entry(1.0, "cpg.s_flexor = false") + entry(2.0, "cpg.dr_flexor = -2"),
     "schedule[2].set.cpg.dr_flexor = -2: never in force: cpg.s_flexor is false from t = 2.0 s to the end of the run "
     "(in force: r_flexor + s_flexor * dr_flexor, eq. 3); set cpg.s_flexor = true too, or ask for the reversibility: "
     "cpg.r_flexor = 3"),
])
def test_a_change_that_cannot_take_effect_is_refused_with_one_line_and_exit_2(fmus, tmp_path, capsys, schedule,
                                                                                message):
    path = write(tmp_path, schedule)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == f"obbcpg run: {path}: {message}\n"
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("schedule", [
    entry(1.0, "cpg.r_flexor = 1"),                                          # the least reversibility
    entry(1.0, "cpg.dr_flexor = -2") + entry(2.0, "cpg.s_flexor = true"),    # s comes later, while dr holds
    entry(1.0, "cpg.s_flexor = true") + entry(2.0, "cpg.dr_flexor = -2"),    # s already true
    entry(1.0, "cpg.r_flexor = 3") + entry(2.0, "cpg.s_flexor = false, cpg.dr_flexor = 0"),  # back, signal off
])
def test_a_change_that_takes_effect_loads(fmus, tmp_path, schedule):
    assert load_scenario(write(tmp_path, schedule)).schedule
