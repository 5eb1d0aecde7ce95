"""A reference recorded coarser than the run (mujoco_transitions records every 0.05 s, 5 steps):
a run recorded at every step is compared only where the reference has a sample -- contact
signals at its recorded points, discrete signals there and over the step after each -- and
passes; a broken contact or discrete signal at those points still fails
(docs/conformance.md, "The rules")."""

import re

import numpy as np
import pytest

from obbcpg.conformance.check import check_scenario
from obbcpg.conformance.crosscheck import read_table
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario

from conftest import SCENARIOS  # noqa: E402

RECORDED = 1201  #: points of 0..60 s every 0.05 s


@pytest.fixture(scope="module")
def every_step(native_build, tmp_path_factory):
    """mujoco_transitions run by the native FMI 2 FMUs, recorded at every communication step."""
    if not (native_build / "fmi2" / "MujocoHexapod.fmu").exists():
        pytest.skip("MujocoHexapod.fmu is not built natively here (no mujoco wheel)")
    folder = tmp_path_factory.mktemp("every_step")
    text = (SCENARIOS / "mujoco_transitions.toml").read_text()
    assert "\ninterval = 0.05" in text
    path = folder / "every_step.toml"
    path.write_text(text.replace("\ninterval = 0.05", "\n# every step"))
    run = run_scenario(load_scenario(path, fmus="native-fmi2"), log=None)
    assert run.rows == 6001
    return run.write_csv(folder / "every_step.csv")


def check(result):
    return check_scenario(SCENARIOS / "mujoco_transitions.toml", result)


def edited(source, folder, signal, rows):
    """A copy of result CSV `source` with the 0/1 column `signal` flipped at the data rows `rows`."""
    lines = source.read_text().splitlines()
    column = lines[0].split(",").index(signal)
    for row in rows:
        cells = lines[row + 1].split(",")
        cells[column] = str(1 - int(float(cells[column])))
        lines[row + 1] = ",".join(cells)
    path = folder / f"{signal}.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_an_every_step_run_meets_the_coarse_reference_at_its_points(every_step):
    report = check(every_step)
    text = report.text()
    assert report.passed, text
    assert "recorded every 0.05 s: discrete and contact signals compared at those points only" in text
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        assert re.search(rf"legs\.contact_{leg} +contact +<= 24 differ +pass  worst deviation 0 over {RECORDED} "
                         "samples", text), text


def test_a_contact_broken_between_the_recorded_points_is_not_compared(every_step, tmp_path):
    between = [n for n in range(6001) if n % 5]
    path = edited(every_step, tmp_path, "legs.contact_L1", between)
    flipped = read_table(path).column("legs.contact_L1") != read_table(every_step).column("legs.contact_L1")
    assert flipped.sum() == len(between) == 4800
    assert check(path).passed


def test_a_contact_broken_at_more_recorded_points_than_contact_tol_fails(every_step, tmp_path):
    rows = list(range(0, 5 * 25, 5))  # 25 recorded points; 2 % of 1201 allows 24
    report = check(edited(every_step, tmp_path, "legs.contact_L1", rows))
    assert not report.passed
    failing = report.closest.first_failure()
    assert (failing.signal, failing.failing, failing.samples) == ("legs.contact_L1", 25, RECORDED)


def test_a_discrete_signal_flipped_at_one_recorded_point_fails(every_step, tmp_path):
    report = check(edited(every_step, tmp_path, "legs.body_contact", [3000]))  # t = 30 s, a recorded point
    assert not report.passed
    failing = report.closest.first_failure()
    assert failing.signal == "legs.body_contact" and np.isclose(failing.first_bad, 30.0)
