"""`obbcpg refs`: the committed reference traces are what the independent path (exact core, leg
model driven by hand, no FMI) regenerates; they hold the paper's values and the scenarios'
timing; they follow the master's coupling (Gauss-Seidel, Jacobi, initial exchange)."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_ref_opt_file

from obbcpg import cli
from obbcpg.conformance.crosscheck import signal_kinds

from conftest import BUILT, COMMITTED_SCENARIOS, SCENARIOS  # noqa: E402
NAMES = ("paper_fig2a", "paper_fig3", "hexapod_wave", "hexapod_tripod", "hexapod_transitions", "quadruped_walk_trot",
         "mujoco_tripod")  # one physics scenario: the others take MuJoCo as long each


def read(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    return rows[0], np.array(rows[1:], dtype=float)


def column(path: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    names, rows = read(path)
    return rows[:, 0], rows[:, names.index(name)]


def test_committed_refs_equal_what_refs_regenerates(fmus, tmp_path, capsys):
    assert cli.main(["refs", "--out", str(tmp_path), *(str(SCENARIOS / f"{n}.toml") for n in NAMES)]) == 0
    fresh = sorted(p.name for p in tmp_path.iterdir())
    committed = sorted(p.name for n in NAMES for p in COMMITTED_SCENARIOS.glob(f"{n}_*"))
    assert fresh == committed
    for name in fresh:
        ours, theirs = tmp_path / name, COMMITTED_SCENARIOS / name
        assert theirs.stat().st_size < 1_000_000, name
        if not name.endswith("_ref.csv"):
            assert ours.read_text() == theirs.read_text(), name
            continue
        header, new = read(ours)
        old_header, old = read(theirs)
        scenario = max((n for n in NAMES if name.startswith(f"{n}_")), key=len)
        kinds = signal_kinds(COMMITTED_SCENARIOS / f"{scenario}.toml")
        assert header == old_header and new.shape == old.shape, name
        assert np.array_equal(new[:, 0], old[:, 0]), name
        for c, signal in enumerate(header[1:], start=1):
            if kinds[signal] in ("discrete", "contact"):
                assert np.array_equal(new[:, c], old[:, c]), (name, signal)
            else:  # the same arithmetic; allow the last bit of another machine's libm
                span = np.ptp(old[:, c])
                np.testing.assert_allclose(new[:, c], old[:, c], rtol=0, atol=1e-12 * span + 1e-15, err_msg=signal)


def test_every_committed_reference_trace_stays_under_1_mb():
    for path in COMMITTED_SCENARIOS.glob("*_ref.csv"):
        assert path.stat().st_size < 1_000_000, path.name


def test_opt_files_are_read_by_fmpys_cross_check_reader():
    for name in NAMES:
        opts = read_ref_opt_file(str(SCENARIOS / f"{name}_ref.opt"))
        assert opts["StartTime"] == 0.0 and opts["RelTol"] == 1e-6
        assert opts["AbsTol"] == 1e-6 and opts["RangeTol"] == 1e-5 and opts["TimeTol"] == 1e-9
    assert read_ref_opt_file(str(SCENARIOS / "paper_fig2a_ref.opt"))["StepSize"] == 1.0
    assert read_ref_opt_file(str(SCENARIOS / "hexapod_transitions_ref.opt"))["StopTime"] == 60.0


def test_paper_values_in_the_references():
    """Fig. 2A: steady period 15 s with i active 12 s (3 s per update); Fig. 3: the command at
    40 s acts from update 14 (t = 42 s), where the state is Table 2's (0.24, 0.76)."""
    t, v_i = column(SCENARIOS / "paper_fig2a_ref.csv", "obb.v_i")
    last = v_i[(t >= 90) & (t < 120)]  # two periods of 15 one-second rows
    assert np.array_equal(last[:15], last[15:]) and last[:15].sum() == 12
    t, r_j = column(SCENARIOS / "paper_fig3_ref.csv", "obb.r_j_eff")
    assert set(r_j[t < 42]) == {12} and set(r_j[t >= 42]) == {3}
    _, m_i = column(SCENARIOS / "paper_fig3_ref.csv", "obb.M_i")
    _, m_j = column(SCENARIOS / "paper_fig3_ref.csv", "obb.M_j")
    assert m_i[t == 42] == 0.24 and m_j[t == 42] == 0.76
    assert (SCENARIOS / "paper_fig3_in.csv").read_text() == "time,dr_j,s_j\n0.0,0,0\n40.0,0,0\n40.0,-9,1\n120.0,-9,1\n"
    assert not (SCENARIOS / "paper_fig2a_in.csv").exists()  # no schedule, no input file


def test_hexapod_transitions_commands_act_from_the_next_update():
    t, r = column(SCENARIOS / "hexapod_transitions_ref.csv", "cpg.r_flexor_eff")
    assert set(r[t < 20.1 - 1e-9]) == {5}  # update 200 (t = 20 s) is still under 5/1
    assert set(r[(t > 20.1 - 1e-9) & (t < 40.1 - 1e-9)]) == {3}
    assert set(r[t > 40.1 - 1e-9]) == {1}
    names, rows = read(SCENARIOS / "hexapod_transitions_ref.csv")
    assert np.all(np.diff(rows[:, 0]) > 0) and len(names) == 30  # time + 14 CPG + 15 leg signals


def test_refs_need_no_fmi_calls_and_no_runner(fmus, tmp_path):
    """With the master and pythonfmu unimportable and fmpy unable to load an FMU, refs still
    writes the same files (it reads only the scenario and the FMUs' modelDescription)."""
    code = f"""
import sys
for name in ("obbcpg.cosim.master", "obbcpg.cosim.ssp", "obbcpg.conformance.check", "pythonfmu"):
    sys.modules[name] = None
import fmpy, fmpy.fmi2
def refuse(*args, **kwargs):
    raise RuntimeError("an FMU was loaded")
fmpy.fmi2._FMU2.__init__ = refuse
fmpy.simulate_fmu = fmpy.extract = refuse
from obbcpg.cosim.scenario import load_scenario
from obbcpg.conformance.reference import write_references
for name in ("paper_fig3", "hexapod_wave"):
    write_references(load_scenario({str(SCENARIOS)!r} + "/" + name + ".toml"), {str(tmp_path)!r})
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    for name in ("paper_fig3_ref.csv", "paper_fig3_in.csv", "hexapod_wave_ref.opt"):
        assert (tmp_path / name).read_text() == (SCENARIOS / name).read_text()
    names, rows = read(tmp_path / "hexapod_wave_ref.csv")
    assert np.allclose(rows, read(SCENARIOS / "hexapod_wave_ref.csv")[1], rtol=0, atol=1e-12)


def short_walk(tmp_path: Path, algorithm: str, initial_exchange: bool) -> Path:
    """hexapod_transitions compressed to 3 s (changes at 1 s and 2 s) with the given master."""
    text = (SCENARIOS / "hexapod_transitions.toml").read_text()
    text = text.replace("stop = 60.0", "stop = 3.0").replace("time = 20.0", "time = 1.0").replace("time = 40.0", "time = 2.0")
    text = text.replace('algorithm = "gauss-seidel"',
                        f'algorithm = "{algorithm}"\ninitial_exchange = {str(initial_exchange).lower()}')
    folder = tmp_path / f"{algorithm}-{initial_exchange}"
    folder.mkdir()
    path = folder / "walk.toml"
    path.write_text(text)
    assert cli.main(["refs", "--update", str(path)]) == 0
    return path


@pytest.mark.parametrize("algorithm, initial_exchange", [("gauss-seidel", True), ("jacobi", True), ("jacobi", False)])
def test_reference_follows_the_masters_coupling(fmus, tmp_path, capsys, algorithm, initial_exchange):
    path = short_walk(tmp_path, algorithm, initial_exchange)
    assert cli.main(["check", str(path)]) == 0, capsys.readouterr().out


def test_a_gauss_seidel_run_fails_against_a_jacobi_reference(fmus, tmp_path, capsys):
    """Jacobi hands the legs the CPG output of t_n, Gauss-Seidel that of t_n+1. In the wave, L3
    swings at update 0 (both masters give the first step update 0's output) and its extensor
    fires at update 1 (t = 0.1 s): the foot lands at 0.1 s with Gauss-Seidel, at 0.11 s with
    Jacobi. A Gauss-Seidel run judged against the Jacobi reference fails there."""
    seidel, jacobi = short_walk(tmp_path, "gauss-seidel", True), short_walk(tmp_path, "jacobi", True)
    for path, lands in ((seidel, 0.1), (jacobi, 0.11)):
        t, contact = column(path.parent / "walk_ref.csv", "legs.contact_L3")
        changes = t[np.flatnonzero(np.diff(contact)) + 1]
        assert np.allclose(changes[:2], [0.01, lands]), (path, changes[:3])
    (seidel.parent / "walk_ref.csv").write_bytes((jacobi.parent / "walk_ref.csv").read_bytes())
    capsys.readouterr()
    assert cli.main(["check", str(seidel)]) == 1
    out = capsys.readouterr().out
    line = next(line for line in out.splitlines() if "legs.contact_L3" in line)
    assert "FAIL" in line and "first at t = 0.1 s (result 1, reference 0)" in line, line
    assert all("pass" in line for line in out.splitlines() if " cpg." in line)  # the CPG's timing is the same
