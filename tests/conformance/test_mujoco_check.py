"""`obbcpg check` on the physical hexapod (MujocoHexapod.fmu): the independent path (the CPG core
driving core.mujoco_body, no FMI) is met by the FMUs under Gauss-Seidel and Jacobi; contact
signals tolerate CONTACT_TOL of differing communication points and no more; a run with one
leg's commands swapped fails on that leg's contact (docs/conformance.md)."""

import re

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.conformance.check import Reference, compare
from obbcpg.conformance.crosscheck import CONTACT_TOL, Table
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario

from conftest import BUILT, SCENARIOS  # noqa: E402

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def short_tripod(fmus, tmp_path_factory):
    """mujoco_tripod cut to 2 s, with its references written by `obbcpg refs` beside it."""
    folder = tmp_path_factory.mktemp("mujoco")
    text = (SCENARIOS / "mujoco_tripod.toml").read_text().replace("stop = 10.0", "stop = 2.0")
    path = folder / "mujoco_tripod_short.toml"
    path.write_text(text.replace("../build/", f"{BUILT}/"))
    assert cli.main(["refs", "--update", str(path)]) == 0
    return path


def verdict(out: str, signal: str) -> str:
    return next(line for line in out.splitlines() if line.strip().startswith(signal + " "))


@pytest.mark.parametrize("algorithm, initial_exchange, label", [
    ("gauss-seidel", True, "the Gauss-Seidel reference (the scenario's order)"),
    ("jacobi", True, "the Jacobi reference with initial exchange"),
    ("jacobi", False, "the Jacobi reference without initial exchange")])
def test_the_fmus_meet_the_reference_of_their_masters_semantics(short_tripod, tmp_path, capsys, algorithm,
                                                                initial_exchange, label):
    run = run_scenario(load_scenario(short_tripod), algorithm=algorithm, initial_exchange=initial_exchange, log=None)
    assert cli.main(["check", str(short_tripod), "--result", str(run.write_csv(tmp_path / "run.csv")), "-v"]) == 0
    out = capsys.readouterr().out
    assert out.strip().splitlines()[-1].endswith(f"PASS (61 of 61 signals pass): matches {label}"), out
    assert re.search(r"legs\.contact_L1 +contact +<= 4 differ +pass", out), out  # 2 % of 201 points


def test_a_run_with_one_legs_commands_swapped_fails_on_that_legs_contact(short_tripod, tmp_path, capsys):
    text = short_tripod.read_text()
    wires = [f"cpg.{a}_{leg} -> legs.{b}_{leg}" for leg in LEGS for a, b in
             ((("flexor", "extensor"), ("extensor", "flexor")) if leg == "L1" else
              (("flexor", "flexor"), ("extensor", "extensor")))]
    swapped = re.sub(r"connections = \[.*?\]", "connections = [" + ", ".join(f'"{w}"' for w in wires) + "]", text,
                     flags=re.S)
    path = tmp_path / short_tripod.name
    path.write_text(swapped)
    run = run_scenario(load_scenario(path), log=None)
    code = cli.main(["check", str(short_tripod), "--result", str(run.write_csv(tmp_path / "swapped.csv"))])
    out = capsys.readouterr().out
    assert code == 1, out
    assert "FAIL" in verdict(out, "legs.contact_L1") and "pass" in verdict(out, "cpg.flexor_L1")
    failing = int(re.search(r"(\d+) of 201 samples differ", verdict(out, "legs.contact_L1")).group(1))
    assert failing > 40  # L1 stands when it should swing: far beyond CONTACT_TOL


def contact_reference(values):
    time = np.arange(len(values)) * 0.01
    table = Table(("legs.contact_L1",), time, np.array(values, dtype=float)[:, None], "reference")
    from obbcpg.conformance.crosscheck import Options
    return Reference(table, Options(0.0, time[-1], 0.01, 1e-6, 1e-6, 1e-5, 1e-9), {"legs.contact_L1": "contact"})


@pytest.mark.parametrize("differing, passed", [(2, True), (3, False)])
def test_contacts_may_differ_at_contact_tol_of_the_points_and_no_more(differing, passed):
    points = 101  # 0..1 s every 10 ms: 2 % allows floor(2.02) = 2 differing points
    assert int(CONTACT_TOL * points) == 2
    ref = np.tile([1.0, 1.0, 0.0, 0.0], 26)[:points]
    run = ref.copy()
    run[[10, 50, 90][:differing]] = 1.0 - run[[10, 50, 90][:differing]]
    reference = contact_reference(ref)
    result = Table(("legs.contact_L1",), reference.table.time, run[:, None], "run")
    (v,) = compare(reference, result)
    assert (v.passed, v.failing, v.samples, v.tolerance) == (passed, differing, points, 2.0)
