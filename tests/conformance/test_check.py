"""`obbcpg check`: every scenario passes through the FMUs; deliberately broken runs fail with a
diagnosis naming the signal and the time; results of other tools (fmpy's command line) are
judged by the documented rules; bad input is one line and exit code 2."""

import csv
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.conformance.check import Reference, compare
from obbcpg.conformance.crosscheck import Options, Table, signal_kinds
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.scenario import load_scenario
from obbcpg.core.simulate import simulate
from obbcpg.core.topology import OBB

from conftest import BUILT, REPO, SCENARIOS  # noqa: E402
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
FMPY = Path(sys.executable).parent / "fmpy"
FIG2A_VALUES = ["r_i", "3", "r_j", "12", "M_i_start", "0.66", "M_j_start", "0.34", "update_period", "3.0"]


def check(capsys, *args, verbose: bool = True) -> tuple[int, str, str]:
    code = cli.main(["check", *map(str, args), *(["-v"] if verbose else [])])
    out, err = capsys.readouterr()
    return code, out, err


def verdict(out: str, signal: str) -> str:
    """The verdict line of one signal."""
    lines = [line for line in out.splitlines() if line.split()[:1] == [signal]]
    assert len(lines) == 1, out
    return lines[0]


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    return [name.strip('"') for name in rows[0]], np.array(rows[1:], dtype=float)


def write_csv(path: Path, names: list[str], rows: np.ndarray) -> Path:
    with open(path, "w") as out:
        out.write(",".join(names) + "\n")
        for row in rows:
            out.write(",".join(repr(float(x)) for x in row) + "\n")
    return path


def first_change(path: Path, signal: str) -> float:
    """Time (s) of the first change of a reference signal, read from the reference file."""
    names, rows = read_csv(path)
    column = rows[:, names.index(signal)]
    return float(rows[np.flatnonzero(column != column[0])[0], 0])


def scenario_copy(tmp_path: Path, name: str, edit=lambda text: text) -> Path:
    """The scenario, edited, under its own name in tmp_path, with the committed references beside it."""
    text = edit((SCENARIOS / f"{name}.toml").read_text())
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    for ref in SCENARIOS.glob(f"{name}_*"):
        shutil.copy(ref, tmp_path / ref.name)
    return path


@pytest.fixture(scope="module")
def wave_csv(fmus, tmp_path_factory) -> Path:
    """hexapod_wave run through the FMUs, as our runner writes it."""
    result = run_scenario(load_scenario(SCENARIOS / "hexapod_wave.toml"), log=None)
    return result.write_csv(tmp_path_factory.mktemp("wave") / "hexapod_wave.csv")


# -- every scenario passes -----------------------------------------------------------------
def test_every_scenario_passes_through_the_fmus_in_a_line_each(fmus, capsys):
    code, out, err = check(capsys, *sorted(SCENARIOS.glob("*.toml")), verbose=False)
    assert code == 0, out + err
    names = ("hexapod_transitions", "hexapod_tripod", "hexapod_wave", "mujoco_medium", "mujoco_transitions",
             "mujoco_tripod", "mujoco_wave", "paper_fig2a", "paper_fig3", "quadruped_walk_trot")
    lines = out.splitlines()
    assert [line.partition(": PASS (")[0] for line in lines[:-1]] == list(names), out
    assert lines[-1] == "10 of 10 scenarios pass"


def test_a_failing_scenario_prints_its_signals_without_verbose(wave_csv, tmp_path, capsys):
    names, rows = read_csv(wave_csv)
    rows[:, names.index("legs.angle_L1")] += 1e-3
    path = tmp_path / "off.csv"
    write_csv(path, names, rows)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path, verbose=False)
    assert code == 1 and "FAIL" in verdict(out, "legs.angle_L1"), out
    assert len(out.splitlines()) == 31  # the heading, the 29 signals, the verdict


def test_our_own_csv_passes_as_a_result_file(wave_csv, capsys):
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", wave_csv)
    assert code == 0, out


def test_a_result_printed_with_6_significant_digits_passes(wave_csv, tmp_path, capsys):
    """docs/conformance.md: the tube leaves room for a tool that prints fewer digits."""
    names, rows = read_csv(wave_csv)
    path = tmp_path / "six_digits.csv"
    path.write_text(",".join(names) + "\n" + "".join(
        ",".join([repr(float(row[0]))] + [format(x, ".6g") for x in row[1:]]) + "\n" for row in rows))
    code, out, err = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path)
    assert code == 0, out + err


# -- deliberately broken runs ----------------------------------------------------------------
def test_a_reversibility_off_by_one_fails_at_the_first_differing_update(fmus, tmp_path, capsys):
    path = scenario_copy(tmp_path, "paper_fig2a", lambda t: t.replace("r_j = 12", "r_j = 11"))
    code, out, _ = check(capsys, path)
    assert code == 1
    # Where the outputs part, by the exact core: update k is at t = 3 k s.
    right = simulate(OBB, (3, 12), [(0.66, 0.34)], 40, exact=True).v
    wrong = simulate(OBB, (3, 11), [(0.66, 0.34)], 40, exact=True).v
    k = int(np.flatnonzero((right != wrong).any(axis=1))[0])
    line = verdict(out, "obb.v_i")
    assert "FAIL" in line and f"first at t = {3 * k:g} s" in line, line
    assert "FAIL" in verdict(out, "obb.r_j_eff") and "first at t = 0 s (result 11, reference 12)" in out
    assert "paper_fig2a: FAIL" in out


def test_outputs_shifted_by_one_update_fail(wave_csv, tmp_path, capsys):
    names, rows = read_csv(wave_csv)
    shifted = rows.copy()
    per_update = 10  # 0.1 s updates, 0.01 s rows
    for c, name in enumerate(names):
        if name.startswith("cpg."):
            shifted[per_update:, c] = rows[:-per_update, c]
    path = write_csv(tmp_path / "shifted.csv", names, shifted)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path)
    assert code == 1
    ref = SCENARIOS / "hexapod_wave_ref.csv"
    for leg in LEGS:
        line = verdict(out, f"cpg.flexor_{leg}")
        assert "FAIL" in line and f"first at t = {first_change(ref, f'cpg.flexor_{leg}'):g} s" in line, line
        assert "pass" in verdict(out, f"legs.angle_{leg}")  # the legs' columns were left alone


def test_two_legs_columns_swapped_fail(wave_csv, tmp_path, capsys):
    names, rows = read_csv(wave_csv)
    swap = {f"{p}_L1": f"{p}_R1" for p in ("cpg.flexor", "cpg.extensor", "legs.angle", "legs.contact")}
    swap.update({b: a for a, b in swap.items()})
    path = write_csv(tmp_path / "swapped.csv", [swap.get(n, n) for n in names], rows)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path)
    assert code == 1
    _, ref = read_csv(SCENARIOS / "hexapod_wave_ref.csv")
    ref_names, _ = read_csv(SCENARIOS / "hexapod_wave_ref.csv")
    differ = ref[:, ref_names.index("legs.contact_L1")] != ref[:, ref_names.index("legs.contact_R1")]
    line = verdict(out, "legs.contact_L1")
    assert "FAIL" in line and f"first at t = {ref[np.flatnonzero(differ)[0], 0]:g} s" in line, line
    for signal in swap:
        assert "FAIL" in verdict(out, signal)
    for leg in ("L2", "L3", "R2", "R3"):
        assert "pass" in verdict(out, f"legs.angle_{leg}") and "pass" in verdict(out, f"cpg.flexor_{leg}")


def test_a_leg_parameter_off_by_5_percent_fails(fmus, tmp_path, capsys):
    with open(REPO / "models" / "legs.toml", "rb") as stream:
        torque = tomllib.load(stream)["parameters"]["protractor_torque"]["value"]
    path = scenario_copy(tmp_path, "hexapod_wave", lambda t: t.replace(
        '[instances.legs]\nfmu = "LegDynamics"',
        f'[instances.legs]\nfmu = "LegDynamics"\nparameters = {{ protractor_torque = {1.05 * torque!r} }}'))
    code, out, _ = check(capsys, path)
    assert code == 1
    for leg in LEGS:
        line = verdict(out, f"legs.angle_{leg}")
        assert "FAIL" in line and "outside the tube; worst deviation" in line and " at t = " in line, line
        assert "pass" in verdict(out, f"cpg.flexor_{leg}")  # the CPG is not touched by a leg parameter
    assert "FAIL" in verdict(out, "legs.body_position")
    *_, line, note = out.strip().splitlines()  # the references are of the scenario before the edit: the note says so
    assert note == f"hexapod_wave: the references were made from another version of this scenario: obbcpg refs " \
                   f"--update {path}"
    assert "first failing signal legs.angle_" in line and "also tried the Jacobi reference" in line, line


def last_line(out: str) -> str:
    return out.strip().splitlines()[-1]


# -- which semantics a run matches, and why one fails ----------------------------------------
@pytest.mark.parametrize("initial_exchange, label", [(True, "the Jacobi reference with initial exchange"),
                                                     (False, "the Jacobi reference without initial exchange")])
def test_a_jacobi_run_matches_its_jacobi_reference(fmus, tmp_path, capsys, initial_exchange, label):
    run = run_scenario(load_scenario(SCENARIOS / "hexapod_wave.toml"), algorithm="jacobi",
                       initial_exchange=initial_exchange, log=None)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", run.write_csv(tmp_path / "j.csv"))
    assert code == 0, out
    assert last_line(out) == f"hexapod_wave: PASS (29 of 29 signals pass): matches {label}"


def test_our_gauss_seidel_run_matches_the_scenarios_own_reference(wave_csv, capsys):
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", wave_csv)
    assert code == 0 and last_line(out).endswith("matches the Gauss-Seidel reference (the scenario's order)"), out


def test_a_lone_fmu_has_one_reference_for_every_semantics(capsys):
    assert not list(SCENARIOS.glob("paper_fig3_*jacobi*")) and list(SCENARIOS.glob("hexapod_wave_jacobi*"))
    code, out, _ = check(capsys, SCENARIOS / "paper_fig3.toml", "--result", SCENARIOS / "paper_fig3_ref.csv")
    assert code == 0 and "every coupling semantics gives the same traces" in last_line(out)


def test_a_run_one_step_late_fails_and_is_recognised_as_shifted(wave_csv, tmp_path, capsys):
    """Every value one communication step late (a master recording before the step, say)."""
    names, rows = read_csv(wave_csv)
    late = rows.copy()
    late[1:, 1:] = rows[:-1, 1:]
    path = write_csv(tmp_path / "late.csv", names, late)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path)
    assert code == 1
    verdict_line = last_line(out)
    assert verdict_line.startswith("hexapod_wave: FAIL") and "; also tried " in verdict_line
    signal, at = re.search(r"first failing signal (\S+) at t = (\S+) s", verdict_line).groups()
    assert "FAIL" in verdict(out, signal) and float(at) > 0, out
    assert verdict_line.endswith("the run is the Gauss-Seidel reference (the scenario's order) shifted one "
                                 "communication step late (values passed or recorded one step off)")
    # The unshifted run is no shifted reference: the diagnosis is not made up.
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", wave_csv)
    assert "shifted" not in out


def test_the_swap_and_the_weak_torque_name_the_first_failing_signal_despite_other_references(wave_csv, tmp_path,
                                                                                              capsys):
    names, rows = read_csv(wave_csv)
    swap = {"legs.angle_L1": "legs.angle_R1", "legs.angle_R1": "legs.angle_L1"}
    path = write_csv(tmp_path / "swapped.csv", [swap.get(n, n) for n in names], rows)
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", path)
    assert code == 1 and "first failing signal legs.angle_" in last_line(out), out
    assert "also tried the Jacobi reference with initial exchange: " in last_line(out)
    assert "no reference shifted by one communication step" in last_line(out)


def test_a_run_of_another_scenario_fails_against_every_semantics(capsys):
    """The tripod's Jacobi reference, as a Jacobi run of the tripod, checked as the wave."""
    code, out, _ = check(capsys, SCENARIOS / "hexapod_wave.toml", "--result", SCENARIOS / "hexapod_tripod_jacobi_ref.csv")
    assert code == 1
    line = last_line(out)
    assert line.startswith("hexapod_wave: FAIL") and "first failing signal cpg." in line and " at t = 0 s" in line, line
    # ... and the tripod's run passes as the tripod.
    code, out, _ = check(capsys, SCENARIOS / "hexapod_tripod.toml", "--result", SCENARIOS / "hexapod_tripod_jacobi_ref.csv")
    assert code == 0 and last_line(out).endswith("matches the Jacobi reference with initial exchange"), out


# -- another tool's result: fmpy's command line --------------------------------------------
def fmpy_simulate(tmp_path: Path, name: str, *extra: str) -> Path:
    out = tmp_path / f"{name}.csv"
    done = subprocess.run([str(FMPY), "simulate", str(BUILT / "ObbCpg.fmu"), "--start-values", *FIG2A_VALUES,
                           "--output-interval", "1", "--stop-time", "120", "--output-file", str(out), *extra],
                          capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return out


def test_fmpy_simulate_on_the_command_line_passes_for_paper_fig2a(fmus, tmp_path, capsys):
    result = fmpy_simulate(tmp_path, "fig2a")
    assert result.read_text().startswith('"time","v_i"')  # fmpy's own style: quoted, bare names
    code, out, _ = check(capsys, SCENARIOS / "paper_fig2a.toml", "--result", result, "--instance", "obb")
    assert code == 0, out
    names = read_csv(result)[0][1:]
    maps = [f"--map={n}=obb.{n}" for n in names]
    code, out, _ = check(capsys, SCENARIOS / "paper_fig2a.toml", "--result", result, *maps)
    assert code == 0, out
    # The same run is not Fig. 3 (no transition): judged against that reference it fails at 42 s.
    code, out, _ = check(capsys, SCENARIOS / "paper_fig3.toml", "--result", result, "--instance", "obb")
    assert code == 1 and "first at t = 42 s (result 12, reference 3)" in verdict(out, "obb.r_j_eff")


def test_fmpy_with_the_input_file_passes_for_paper_fig3(fmus, tmp_path, capsys):
    """docs/conformance.md's recipe: the _in.csv of a lone FMU has its bare names, fmpy's --input-file."""
    assert (SCENARIOS / "paper_fig3_in.csv").read_text().startswith("time,dr_j,s_j\n")
    result = fmpy_simulate(tmp_path, "fig3", "--input-file", str(SCENARIOS / "paper_fig3_in.csv"))
    code, out, _ = check(capsys, SCENARIOS / "paper_fig3.toml", "--result", result, "--instance", "obb")
    assert code == 0, out


# -- the rules on other time grids ---------------------------------------------------------
OPTIONS = Options(start=0.0, stop=2.0, step=1.0, rel_tol=1e-6, abs_tol=1e-6, range_tol=1e-4, time_tol=1e-9)


def reference(names, time, values) -> Reference:
    kinds = signal_kinds(SCENARIOS / "hexapod_wave.toml")
    return Reference(Table(tuple(names), np.array(time, float), np.array(values, float), "ref"), OPTIONS,
                     {name: kinds[name] for name in names})


def result(names, time, values) -> Table:
    return Table(tuple(names), np.array(time, float), np.array(values, float), "result.csv")


def test_continuous_signals_are_interpolated_linearly_between_result_samples():
    ref = reference(["legs.angle_L1"], [0, 1, 2], [[0.0], [0.5], [1.0]])
    tube = 1e-6 + 1e-4 * 1.0
    assert compare(ref, result(["legs.angle_L1"], [0, 2], [[0.0], [1.0]]))[0].passed  # 0.5 at t = 1
    off = compare(ref, result(["legs.angle_L1"], [0, 2], [[0.0], [1.0 + 2.5 * tube]]))[0]
    assert not off.passed and off.at == 2.0 and off.failing == 2  # 1.25 tube at t = 1, 2.5 at t = 2


def test_discrete_signals_are_held_and_compared_at_result_samples_too():
    ref = reference(["legs.contact_L1"], [0, 1, 2], [[1], [0], [0]])
    assert compare(ref, result(["legs.contact_L1"], [0, 0.5, 1, 1.5, 2], [[1], [1], [0], [0], [0]]))[0].passed
    # A change half a step early lies between the reference's samples: still caught.
    early = compare(ref, result(["legs.contact_L1"], [0, 0.5, 1, 2], [[1], [0], [0], [0]]))[0]
    assert not early.passed and early.at == 0.5 and early.failing == 1
    # A repeated time is an event: the later row is the value from then on.
    assert compare(ref, result(["legs.contact_L1"], [0, 1, 1, 2], [[1], [1], [0], [0]]))[0].passed


# -- bad input: one line, exit 2 -------------------------------------------------------------
def fig2a_result(tmp_path: Path, edit) -> Path:
    """A result equal to the paper_fig2a reference, then edited line by line."""
    lines = (SCENARIOS / "paper_fig2a_ref.csv").read_text().splitlines()
    path = tmp_path / "result.csv"
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


def drop_column(lines, name):
    index = lines[0].split(",").index(name)
    return [",".join(c for i, c in enumerate(line.split(",")) if i != index) for line in lines]


def test_a_copy_of_the_reference_passes(capsys, tmp_path):
    code, out, _ = check(capsys, SCENARIOS / "paper_fig2a.toml", "--result", fig2a_result(tmp_path, lambda x: x))
    assert code == 0, out


BAD = {
    "missing signal": (lambda lines: drop_column(lines, "obb.M_j"), "no column for signal obb.M_j"),
    "time beyond the span": (lambda lines: lines + ["121.0" + lines[-1][lines[-1].index(","):]],
                             "data row 122: time 121.0 s is outside the reference span 0..120 s"),
    "span not covered": (lambda lines: lines[:62], "covers t = 0..60 s; the reference spans 0..120 s"),
    "time decreasing": (lambda lines: lines[:4] + [lines[5], lines[4]] + lines[6:],
                        "line 6: time 3.0 s is before the previous row's 4.0 s; times must increase"),
    "not a number": (lambda lines: [lines[0], lines[1].replace(",1,", ",one,", 1)] + lines[2:],
                     "line 2, column obb.v_i: 'one' is not a finite number"),
    "not finite": (lambda lines: [lines[0], lines[1].replace("0.66", "nan", 1)] + lines[2:],
                   "line 2, column obb.M_i: 'nan' is not a finite number"),
    "short row": (lambda lines: lines[:3] + [lines[3].rsplit(",", 1)[0]] + lines[4:], "line 4: 10 cells, the header has 11"),
    "empty file": (lambda lines: [], "empty first line; expected a header row"),
    "header only": (lambda lines: lines[:1], "no data rows after the header"),
    "duplicate column": (lambda lines: [lines[0].replace("obb.M_j", "obb.M_i")] + lines[1:],
                         "line 1: column 'obb.M_i' appears twice"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_result_file_is_one_line_naming_file_and_signal_or_row(capsys, tmp_path, case):
    edit, message = BAD[case]
    path = fig2a_result(tmp_path, edit)
    code, out, err = check(capsys, SCENARIOS / "paper_fig2a.toml", "--result", path)
    assert code == 2, out + err
    assert len(err.strip().splitlines()) == 1 and str(path) in err and message in err, err


def test_bad_arguments_and_missing_files_exit_2(capsys, tmp_path):
    fig2a = SCENARIOS / "paper_fig2a.toml"
    code, _, err = check(capsys, fig2a, "--result", tmp_path / "nothing.csv")
    assert code == 2 and f"{tmp_path / 'nothing.csv'}: no such result file" in err
    good = fig2a_result(tmp_path, lambda x: x)
    code, _, err = check(capsys, fig2a, "--result", good, "--map", "v_i")
    assert code == 2 and "--map 'v_i': write COLUMN=SIGNAL" in err
    code, _, err = check(capsys, fig2a, "--result", good, "--map", "v_k=obb.v_i")
    assert code == 2 and "mapping v_k=obb.v_i: no column 'v_k'" in err
    code, _, err = check(capsys, fig2a, SCENARIOS / "paper_fig3.toml", "--result", good)
    assert code == 2 and "give exactly one scenario" in err
    lonely = tmp_path / "lonely.toml"
    lonely.write_text("")
    code, _, err = check(capsys, lonely, "--result", good)
    assert code == 2 and f"{tmp_path / 'lonely_ref.csv'}: no reference trace" in err
    shutil.copy(SCENARIOS / "paper_fig2a_ref.csv", tmp_path / "lonely_ref.csv")
    (tmp_path / "lonely_ref.opt").write_text("StartTime, 0.0\nStopTime, 120.0\nStepSize, one\n")
    code, _, err = check(capsys, lonely, "--result", good)
    assert code == 2 and "lonely_ref.opt: line 3 'StepSize, one': write 'Key, number'" in err
