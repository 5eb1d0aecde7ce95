"""Hostile input and faults (issue 17), one group per class of failure: every case asserts
the exit code, the one-line message, that no temporary folder is left and that no good
result is lost; none may crash the host, hang, wrap a value silently or print a traceback.

Cases that could crash the interpreter if the guard regressed (loading a damaged FMU, odd
temporary folders) run `obbcpg` in a subprocess; the others call `obbcpg.cli.main`.
"""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.cosim.recorder import write_csv
from obbcpg.cosim.scenario import INTEGER_RANGE, load_scenario

from conftest import BUILT, SCENARIOS
from fmuhelp import Instance, extracted

FIG3 = (SCENARIOS / "paper_fig3.toml").read_text()
WAVE = (SCENARIOS / "hexapod_wave.toml").read_text().replace("stop = 20.0", "stop = 0.5")


def scenario(folder: Path, name: str, text: str) -> Path:
    """A scenario file in `folder` (its FMUs named by model: the session's build)."""
    path = folder / name
    path.write_text(text)
    return path


def only_line(stderr: str) -> str:
    """The one line `obbcpg` printed on stderr (FMU log lines, `[instance] ...`, aside)."""
    lines = [line for line in stderr.splitlines() if line and not line.startswith(("[", "warning: "))]
    assert len(lines) == 1, stderr
    return lines[0]


def obbcpg(args, tmp_path: Path, tmpdir: Path | None = None, wait: bool = True):
    """Run `obbcpg ARGS` in a subprocess whose temporary folder is `tmpdir` (made empty)."""
    tmpdir = tmpdir or tmp_path / "tmp"
    tmpdir.mkdir(exist_ok=True)
    env = dict(os.environ, TMPDIR=str(tmpdir), TMP=str(tmpdir), TEMP=str(tmpdir))
    proc = subprocess.Popen([sys.executable, "-m", "obbcpg.cli", *map(str, args)], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    if not wait:
        return proc
    stdout, stderr = proc.communicate(timeout=300)
    assert "Traceback" not in stderr, stderr
    assert os.listdir(tmpdir) == [], "a temporary folder was left behind"
    return proc.returncode, stdout, stderr


@pytest.fixture
def main(tmp_path, monkeypatch, capsys):
    """`obbcpg.cli.main(args)` in this process with its own temporary folder: (exit code, stdout, stderr)."""
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmpdir))

    def run(*args):
        code = cli.main([str(a) for a in args])
        out, err = capsys.readouterr()
        assert "Traceback" not in err, err
        assert os.listdir(tmpdir) == [], "a temporary folder was left behind"
        return code, out, err
    return run


def damaged(fmu: Path, folder: Path, name: str, change) -> Path:
    """A copy of `fmu` whose members pass through change(name, bytes) -> bytes or None (dropped)."""
    copy = folder / f"{name}.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(copy, "w") as target:
        for item in source.infolist():
            data = change(item.filename, source.read(item))
            if data is not None:
                target.writestr(item, data)
    return copy


# -- 1. host crashes from ordinary input ------------------------------------------------------
@pytest.mark.parametrize("file_name, tmp_name", [("wave(1).toml", "tmp"), ("wave [1] 50%.toml", "t m(p)%#é")],
                         ids=["parentheses", "spaces-percent-unicode"])
def test_a_run_survives_names_a_file_uri_must_encode(fmus, tmp_path, file_name, tmp_name):
    path = scenario(tmp_path, file_name, WAVE)
    code, out, err = obbcpg(["run", path, "--out", tmp_path / "out"], tmp_path, tmp_path / tmp_name)
    assert code == 0, err
    assert f"results: {tmp_path / 'out' / path.stem}.csv (51 rows)" in out


@pytest.mark.parametrize("what, change, message", [
    ("truncated binary", lambda n, d: d[: len(d) // 3] if n.startswith("binaries/") else d,
     r"binaries/linux64/ObbCpg.so is not a loadable library \(cut short: \d+ bytes"),
    ("binary missing its last bytes", lambda n, d: d[:-64] if n.startswith("binaries/") else d,
     r"binaries/linux64/ObbCpg.so is not a loadable library \(cut short"),
    ("missing script", lambda n, d: None if n == "resources/ObbCpg.py" else d,
     r"resources/slavemodule.txt names 'ObbCpg', but resources/ObbCpg.py is missing"),
    ("script that does not compile", lambda n, d: d + b"\n)(\n" if n == "resources/ObbCpg.py" else d,
     r"resources/ObbCpg.py does not compile \(unmatched '\)'"),
])
def test_a_damaged_fmu_is_refused_before_it_is_loaded(fmus, tmp_path, what, change, message):
    fmu = damaged(fmus["ObbCpg"], tmp_path, "Damaged", change)
    path = scenario(tmp_path, "damaged.toml", FIG3.replace('"ObbCpg"', f'"{fmu}"'))
    code, _, err = obbcpg(["run", path, "--out", tmp_path / "out"], tmp_path)
    assert code == 2
    assert re.fullmatch(rf"obbcpg run: {re.escape(str(path))}: instances.obb.fmu = '.*Damaged.fmu': {message}.*",
                        only_line(err))
    assert not (tmp_path / "out").exists()


def test_wrong_type_calls_from_a_host_are_logged_errors_not_crashes(fmus):
    with extracted(fmus["ObbCpg"]) as (unzipdir, md):
        obb = Instance(unzipdir, md, "obb")
        real, integer = obb.vars["v_i"], obb.vars["r_i"]
        before = obb.get("M_i")
        for _ in range(5):  # the third used to crash the host
            assert obb.fmu.getInteger([real.valueReference]) == [0]
        assert obb.fmu.getReal([integer.valueReference]) == [0.0]
        r_i = obb.get("r_i")
        obb.fmu.setBoolean([real.valueReference], [True])
        assert obb.get("M_i") == before and obb.get("r_i") == r_i
        errors = [m for status, m in obb.log if status == 3]
        assert errors[0] == (f"ObbCpg 'obb': getInteger: value reference {real.valueReference} is not a Integer "
                             f"('v_i' is Real); call refused, the instance is in the error state")
        assert len(errors) == 7
        with pytest.raises(Exception, match="fmi2DoStep failed with status 2"):  # refused: Discard
            obb.fmu.doStep(0.0, 1.0)
        obb.free()


# -- 2. integers outside the FMI 2 range ------------------------------------------------------
LOW, HIGH = INTEGER_RANGE


@pytest.mark.parametrize("where, text, entry", [
    ("start value", WAVE.replace("r_flexor = 5", "r_flexor = 4294967297"), "instances.cpg.parameters.r_flexor"),
    ("start value, low", WAVE.replace("dr_flexor = 0", f"dr_flexor = {LOW - 1}"), "instances.cpg.parameters.dr_flexor"),
    ("schedule", WAVE.replace("s_flexor = false, ", "").replace("dr_flexor = 0, ", "")
     + f'\n[[schedule]]\ntime = 0.2\nset = {{ cpg.s_flexor = true, cpg.dr_flexor = {HIGH + 1} }}\n',
     "schedule[0].set.cpg.dr_flexor"),
])
def test_an_integer_outside_the_fmi2_range_is_refused_before_any_fmu_loads(fmus, tmp_path, main, where, text, entry):
    path = scenario(tmp_path, "wrap.toml", text)
    code, _, err = main("run", path, "--out", tmp_path / "out")
    assert code == 2
    assert re.fullmatch(rf"obbcpg run: {re.escape(str(path))}: {re.escape(entry)} = -?\d+: cpg\.\w+ is Integer, "
                        rf"outside the FMI 2 range {LOW}\.\.{HIGH}", only_line(err))
    assert not (tmp_path / "out").exists()


def test_the_ends_of_the_fmi2_integer_range_are_accepted(fmus, tmp_path):
    for value in (LOW, HIGH):
        load_scenario(scenario(tmp_path, "edge.toml", WAVE.replace("dr_flexor = 0", f"dr_flexor = {value}")))


# -- 3. work without bounds -------------------------------------------------------------------
def test_an_update_period_that_needs_too_many_updates_per_step_is_refused_at_once(fmus, tmp_path):
    path = scenario(tmp_path, "tiny.toml", WAVE.replace("update_period = 0.1", "update_period = 1e-12"))
    code, out, err = obbcpg(["run", path, "--out", tmp_path / "out"], tmp_path)
    assert code == 1
    assert re.fullmatch(r"obbcpg run: .*tiny.toml: cpg: fmi2DoStep in the step from t = 0 s returned discard: "
                        r"HexapodCpg 'cpg': step of h = 0.01 s needs 1e\+10 updates of update_period = 1e-12 s; "
                        r"at most 100000 per step; step from t = 0 s refused, state kept; results up to t = 0 s "
                        r"written to .*tiny.csv", only_line(err))


@pytest.mark.parametrize("change, message", [
    (("stop = 0.5", "stop = 1e6"), r"record: 100000001 rows of \d+ variables need \d+\.\d GiB; at most 2 GiB"),
    (("stop = 0.5", "stop = 1e8"), r"experiment: 10000000000 communication steps; at most 1000000000"),
])
def test_a_run_too_large_to_record_is_refused_before_the_fmus_load(fmus, tmp_path, main, change, message):
    path = scenario(tmp_path, "huge.toml", WAVE.replace(*change))
    code, _, err = main("run", path, "--out", tmp_path / "out")
    assert code == 2
    assert re.fullmatch(rf"obbcpg run: .*huge.toml: {message} .*", only_line(err))


@pytest.mark.parametrize("updates", [100_000_000, 3_500_000])
def test_gait_refuses_a_trace_that_does_not_fit(main, tmp_path, updates):
    code, _, err = main("gait", "--updates", updates, "--out", tmp_path / "g.png")
    assert code == 2
    assert re.fullmatch(rf"obbcpg gait: updates = {updates}: must be 0\.\.\d+ \(a trace of this network takes "
                        r"316 bytes per update; at most 128 MiB\)", only_line(err))
    assert not (tmp_path / "g.png").exists()


# -- 4. lost or corrupt data ------------------------------------------------------------------
def test_sigterm_stops_a_run_like_ctrl_c(fmus, tmp_path):
    """SIGTERM while stepping: exit 130, the rows so far written, nothing left in TMPDIR. On a
    loaded machine the signal may still come before the first step (then no rows, one line):
    the run is tried again with a longer wait until it lands in the stepping."""
    path = scenario(tmp_path, "long.toml", WAVE.replace("stop = 0.5", "stop = 600.0"))
    tmpdir = tmp_path / "tmp"
    for wait in (1.0, 3.0, 9.0):
        proc = obbcpg(["run", path, "--out", tmp_path / "out"], tmp_path, wait=False)
        deadline = time.monotonic() + 120
        while not any(tmpdir.iterdir()) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(wait)  # stepping
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130 and "Traceback" not in err
        assert os.listdir(tmpdir) == []
        if err.splitlines() != ["obbcpg run: interrupted"]:  # else: before the first step, no rows to write
            break
    assert re.fullmatch(r"obbcpg run: interrupted; rows up to t = [\d.]+ s in .*long.csv", only_line(err))
    rows = list(csv.reader((tmp_path / "out" / "long.csv").open()))
    assert len(rows) > 2 and all(len(row) == len(rows[0]) for row in rows)


def test_a_failing_rerun_keeps_the_good_result_and_says_so(fmus, tmp_path, main):
    out = tmp_path / "out"
    good = scenario(tmp_path, "rerun.toml", WAVE)
    assert main("run", good, "--out", out)[0] == 0
    kept = {p.name: p.read_bytes() for p in out.iterdir()}
    # within the declared limits, so loaded; refused by the FMU at initialisation (no periodic orbit)
    scenario(tmp_path, "rerun.toml", WAVE.replace("r_extensor = 1", "r_extensor = 2147483647"))
    code, _, err = main("run", good, "--out", out)
    assert code == 1
    assert only_line(err).endswith(f"results up to t = 0 s written to {out / 'rerun_failed.csv'}; the earlier "
                                   f"result {out / 'rerun.csv'} is kept")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name in kept} == kept
    assert sorted(p.name for p in out.iterdir()) == sorted([*kept, "rerun_failed.csv"])


def test_two_runs_into_the_same_folder_never_leave_a_corrupt_file(fmus, tmp_path):
    path = scenario(tmp_path, "both.toml", WAVE.replace("stop = 0.5", "stop = 3.0"))
    runs = [obbcpg(["run", path, "--out", tmp_path / "out", "--algorithm", algorithm], tmp_path,
                   tmp_path / algorithm, wait=False) for algorithm in ("gauss-seidel", "jacobi")]
    for proc in runs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    written = (tmp_path / "out" / "both.csv").read_text()
    wanted = {}
    for algorithm in ("gauss-seidel", "jacobi"):
        assert main_free_run(path, algorithm, tmp_path / algorithm) == 0
        wanted[algorithm] = (tmp_path / algorithm / "both.csv").read_text()
    assert written in wanted.values()
    assert [p.name for p in (tmp_path / "out").iterdir() if p.name.startswith(".")] == []


def main_free_run(path: Path, algorithm: str, out: Path) -> int:
    return cli.main(["run", str(path), "--algorithm", algorithm, "--out", str(out)])


def test_a_write_that_fails_midway_leaves_the_old_file_and_no_temporary(tmp_path):
    path = write_csv(tmp_path / "r.csv", ["x.n"], np.array([0.0, 1.0]), np.array([[1.0], [2.0]]), [True])
    good = path.read_bytes()
    assert path.stat().st_mode & 0o777 == 0o666 & ~current_umask()
    many = np.arange(100_000.0)
    values = np.ones((len(many), 1))
    values[-1] = 0.5  # not whole: refused at the last row, after most of the file was written
    with pytest.raises(ValueError, match=r"x.n: discrete value 0.5 is not a whole number"):
        write_csv(path, ["x.n"], many, values, [True])
    assert path.read_bytes() == good and os.listdir(tmp_path) == ["r.csv"]


def current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_an_fmu_without_its_model_description_is_rebuilt(fmus, tmp_path):
    from obbcpg.fmi.build import built_fingerprint

    dest = tmp_path / "dest"
    dest.mkdir()
    cut = damaged(fmus["ObbCpg"], dest, "ObbCpg", lambda n, d: None if n == "modelDescription.xml" else d)
    assert built_fingerprint(fmus["ObbCpg"]) is not None and built_fingerprint(cut) is None
    code, out, err = obbcpg(["build", "ObbCpg", "--build-dir", dest], tmp_path)  # a fresh process, as the builder needs
    assert code == 0 and f"built {cut}" in out, err
    assert "modelDescription.xml" in zipfile.ZipFile(cut).namelist()
    assert sorted(p.name for p in dest.iterdir() if p.suffix != ".fingerprint" and p.name != "native") == \
        ["ObbCpg.fmu"]  # no partial build beside it


# -- 5. misreported results -------------------------------------------------------------------
def test_a_failing_fmu_with_segments_shorter_than_an_update_exits_1_with_its_message(fmus, tmp_path, main):
    text = FIG3.replace("time = 40.0", "time = 1.0").replace("obb.dr_j = -9", "obb.dr_j = -12")
    path = scenario(tmp_path, "short.toml", text)
    code, out, err = main("run", path, "--out", tmp_path / "out")
    assert code == 1
    assert re.fullmatch(r"obbcpg run: .*short.toml: obb: fmi2DoStep in the step from t = 2 s returned discard: "
                        r"ObbCpg 'obb': effective r_j = 0 at t = 3 s; a reversibility must be >= 1.*", only_line(err))


def test_the_row_of_a_refused_initialisation_shows_the_requested_values(fmus, tmp_path, main):
    path = scenario(tmp_path, "refused.toml", WAVE.replace("r_flexor = 5", "r_flexor = 3")
                    .replace("r_extensor = 1", "r_extensor = 2147483647"))  # no periodic orbit: refused
    code, _, err = main("run", path, "--out", tmp_path / "out")
    assert code == 1 and "initialisation refused" in only_line(err)
    (row,) = csv.DictReader((tmp_path / "out" / "refused.csv").open())
    assert (row["cpg.r_flexor_eff"], row["cpg.r_extensor_eff"]) == ("3", "2147483647")


def test_a_native_fmu_refusing_its_initialisation_is_one_line(native, tmp_path, main):
    path = scenario(tmp_path, "refused.toml", WAVE.replace("r_extensor = 1", "r_extensor = 2147483647"))
    code, _, err = main("run", path, "--fmus", "native", "--out", tmp_path / "out")
    assert code == 1
    assert only_line(err) == (f"obbcpg run: {path}: cpg: exitInitializationMode returned error: HexapodCpg 'cpg': "
                              "no periodic orbit within 100000 updates; initialisation refused")


@pytest.mark.parametrize("command", ["run", "check", "export-ssp"])
def test_a_missing_folder_or_binary_scenario_file_is_named_as_such(tmp_path, main, command):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    for path, message in ((tmp_path / "nope.toml", "no such scenario file"), (tmp_path, "a folder, not a scenario file"),
                          (binary, "not a scenario file: not UTF-8 text (byte 128)")):
        code, _, err = main(command, path)
        assert code == 2
        assert only_line(err).endswith(f"{path}: {message}"), err


# -- 6. the FMI 2.0 state machine of the Python flavour ---------------------------------------
def test_calls_in_the_wrong_state_and_states_of_other_fmus_are_refused(fmus):
    with extracted(fmus["ObbCpg"]) as (obb_dir, obb_md), extracted(fmus["HexapodCpg"]) as (hex_dir, hex_md):
        hexapod = Instance(hex_dir, hex_md, "hex")
        obb = Instance(obb_dir, obb_md, "obb")  # after: fmpy's logger proxy is the last instance's
        obb.fmu.doStep(0.0, 3.0)
        state = obb.fmu.getFMUstate()
        own = obb.fmu.serializeFMUstate(state)
        other = hexapod.fmu.serializeFMUstate(hexapod.fmu.getFMUstate())
        outputs = [obb.get(n) for n in ("M_i", "M_j", "v_i", "v_j")]
        for serialised in (other, b"\x00not json", json.dumps({"M_i": 1}).encode(), own[: len(own) // 2]):
            obb.fmu.setFMUstate(obb.fmu.deSerializeFMUstate(serialised))
            assert [obb.get(n) for n in ("M_i", "M_j", "v_i", "v_j")] == outputs  # nothing half-restored
        errors = [m for s, m in obb.log if s == 3]
        assert len(errors) == 4 and all(m.startswith("ObbCpg 'obb': setFMUstate: ") for m in errors)
        assert "not a state of this ObbCpg FMU" in errors[0] and "not a serialised FMU state" in errors[1]
        fixed = Instance(obb_dir, obb_md, "fixed")
        period = fixed.get("update_period")
        fixed.set("update_period", 0.0)  # fixed after initialisation: refused, no division by zero later
        assert fixed.get("update_period") == period
        assert [m for s, m in fixed.log if s == 3] == [
            "ObbCpg 'fixed': setReal: update_period cannot change after initialisation (only inputs and tunable "
            "parameters can); call refused, the instance is in the error state"]
        with pytest.raises(Exception, match="fmi2DoStep failed with status 2"):
            fixed.fmu.doStep(0.0, 3.0)
        for instance in (obb, hexapod, fixed):
            instance.free()


def test_do_step_before_initialisation_is_refused(fmus):
    from fmpy.fmi2 import FMU2Slave

    with extracted(fmus["ObbCpg"]) as (unzipdir, md):
        probe = Instance(unzipdir, md, "probe")  # its callbacks and log, then a second, uninitialised instance
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="ObbCpg", instanceName="raw")
        fmu.instantiate(loggingOn=True, callbacks=probe._callbacks)
        fmu.setupExperiment(startTime=0.0)
        with pytest.raises(Exception, match="fmi2DoStep failed with status 2"):
            fmu.doStep(0.0, 3.0)
        assert ("ObbCpg 'raw': doStep in the instantiated state; initialise first (enter/exitInitializationMode); "
                "call refused, the instance is in the error state") in [m for s, m in probe.log if s == 3]
        fmu.freeInstance()
        probe.free()


# -- 7. cost ----------------------------------------------------------------------------------
def test_check_keeps_only_the_reference_columns_of_a_result(tmp_path):
    from obbcpg.conformance.crosscheck import read_table

    names = ["time", "obb.v_i"] + [f"extra_{c}" for c in range(200)]
    rows = [[str(r), "1"] + ["0.5"] * 200 for r in range(50)]
    rows[30][150] = "nan"
    path = tmp_path / "wide.csv"
    path.write_text("\n".join(",".join(row) for row in [names, *rows]) + "\n")
    with pytest.raises(ValueError, match=r"line 32, column extra_148: 'nan' is not a finite number"):
        read_table(path, keep={"obb.v_i"})  # a column not kept is still checked
    rows[30][150] = "0.5"
    path.write_text("\n".join(",".join(row) for row in [names, *rows]) + "\n")
    table = read_table(path, keep={"obb.v_i"})
    assert table.names == ("obb.v_i",) and table.values.shape == (50, 1) and len(table.header) == 201


def test_a_schedule_that_toggles_every_step_draws_a_bounded_picture(fmus, tmp_path, main):
    from matplotlib.image import imread

    from obbcpg.plot.run import MAX_CLOSE_UPS

    text = WAVE.replace("stop = 0.5", "stop = 4.0").replace("s_flexor = false, ", "").replace("dr_flexor = 0", "dr_flexor = -2")
    text = text.replace('[record]', "".join(f"[[schedule]]\ntime = {n / 100!r}\nset = {{ cpg.s_flexor = {str(n % 2 == 1).lower()} }}\n"
                                            for n in range(1, 400)) + "[record]")
    path = scenario(tmp_path, "toggle.toml", text)
    code, out, _ = main("run", path, "--out", tmp_path / "out")
    assert code == 0
    close_ups = imread(tmp_path / "out" / "toggle_transitions.png")
    assert close_ups.shape[1] == round((4.6 * MAX_CLOSE_UPS + 1.6) * 110)


def test_a_record_coarser_than_the_cpg_updates_is_not_measured_as_a_gait(fmus, tmp_path, main):
    path = scenario(tmp_path, "fast.toml", WAVE.replace("update_period = 0.1", "update_period = 0.0001"))
    code, out, _ = main("run", path, "--out", tmp_path / "out")
    assert code == 0
    assert ("gait not measured: the CPG updates every 0.0001 s, more often than the record samples (every 0.01 s)"
            in out.splitlines())
    assert out.splitlines()[-3].split()[4:6] == ["not", "measured"]


# -- 8. files refused, shared or not writable (issue 22) --------------------------------------
HEXAPOD = Path(__file__).parents[1] / "models" / "hexapod.toml"


def network_sweep(folder: Path, name: str = "tiny.toml", runs: int = 4, updates: int = 40) -> Path:
    """A sweep of the network core (no FMU, no cluster needed to read it): `runs` random starts."""
    path = folder / name
    path.write_text(f'network = "{HEXAPOD}"\nupdates = {updates}\n[random]\nruns = {runs}\nseed = 3\n'
                    '[random.draw]\npotentials = { uniform = [0.0, 1.0] }\n')
    return path


def tiny_results(folder: Path, sweep: Path, out: Path) -> bytes:
    """The results file of `sweep`, computed in this process without a cluster; its bytes."""
    from obbcpg.sweep.engine import execute_serial
    from obbcpg.sweep.runner import header
    from obbcpg.sweep.spec import load_sweep
    from obbcpg.sweep.table import ResultsTable

    spec = load_sweep(sweep)
    with ResultsTable(out, header(spec), {n: [n] + spec.cells(v) for n, v in spec.runs()}) as table:
        execute_serial(spec, table)
    return out.read_bytes()


@pytest.mark.parametrize("what, content, message", [
    ("foreign results", b"run,x,status\n0,1,ok\n1,2,ok\n2,3,o", "was not written by this sweep"),
    ("random bytes", bytes(np.random.default_rng(5).integers(0, 256, 400, dtype=np.uint8)), r"line \d+: not "),
    ("partial header", b"run,M_F_L1_F_R1,M_F", "was not written by this sweep"),
    ("NUL bytes", b"run\x00,x\n", "was not written by this sweep"),
])
def test_a_sweep_refusing_its_out_file_leaves_it_byte_for_byte(tmp_path, main, what, content, message):
    sweep, out = network_sweep(tmp_path), tmp_path / "notes.csv"
    out.write_bytes(content)
    code, _, err = main("sweep", sweep, "--out", out)
    assert code == 2
    assert re.fullmatch(rf"obbcpg sweep: {re.escape(str(out))}: ({message}).*", only_line(err))
    assert out.read_bytes() == content and sorted(os.listdir(tmp_path)) == ["notes.csv", "tiny.toml", "tmp"]


def test_a_resume_checks_the_whole_file_before_it_drops_a_cut_last_row(tmp_path, main):
    sweep, out = network_sweep(tmp_path), tmp_path / "r.csv"
    lines = tiny_results(tmp_path, sweep, out).decode().splitlines(keepends=True)
    bad = "".join(lines[:2] + [lines[2].replace(",", ",9", 1)] + lines[3:4] + [lines[4][:7]]).encode()
    out.write_bytes(bad)
    code, _, err = main("sweep", sweep, "--out", out)
    assert code == 2 and f"{out}: line 3 (run 1) does not match this sweep's run" in only_line(err)
    assert out.read_bytes() == bad  # the cut last row is still there


def test_a_second_sweep_on_a_results_file_in_use_is_refused_naming_the_holder(tmp_path, main):
    from obbcpg.sweep.table import ResultsTable

    sweep, out = network_sweep(tmp_path), tmp_path / "r.csv"
    before = tiny_results(tmp_path, sweep, out)
    with ResultsTable(out, before.decode().splitlines()[0].split(","), {n: [n] for n in range(4)}):
        code, _, err = main("sweep", sweep, "--out", out)
    assert code == 1
    assert only_line(err) == (f"obbcpg sweep: {out}: another sweep is writing it (process {os.getpid()}, lock "
                              f"{out}.lock); wait for it to end or give another --out")
    assert out.read_bytes() == before and not (tmp_path / "r.csv.lock").exists()


def test_a_lock_left_by_a_killed_sweep_does_not_block_the_next_and_a_taken_port_8787_is_no_noise(tmp_path, main):
    import socket

    sweep, out = network_sweep(tmp_path), tmp_path / "r.csv"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom obbcpg.sweep.table import ResultsTable\n"
                               f"t = ResultsTable({str(out)!r}, ['run'], {{}})\nprint('held', flush=True)\n"
                               "time.sleep(600)"], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline() == "held\n"
    assert main("sweep", sweep, "--out", out)[0] == 1  # held
    holder.kill()
    holder.wait()
    assert (tmp_path / "r.csv.lock").read_text().split() == [str(holder.pid)]  # left behind
    out.unlink()
    port = socket.socket()
    try:
        port.bind(("127.0.0.1", 8787))
        port.listen()
    except OSError:
        pass  # taken already: the case in point
    try:
        code, stdout, err = main("sweep", sweep, "--out", out, "--workers", "1")
    finally:
        port.close()
    assert code == 0 and err == "" and "computed 4 runs on 1 worker(s)" in stdout
    assert not (tmp_path / "r.csv.lock").exists()


#: Two sweeps on each file given, in processes forked from one that has imported the sweep
#: modules (so they start together, within milliseconds): each prints `FILE<TAB>EXIT CODE<TAB>message`.
DRIVER = r"""
import os, sys, time
from obbcpg.sweep.runner import header, names_for, run_batch
from obbcpg.sweep.spec import load_sweep
from obbcpg.sweep.table import ResultsTable, TableInUse
sweep = load_sweep(sys.argv[1])
expected, names = {n: [n] + sweep.cells(v) for n, v in sweep.runs()}, names_for(sweep)
start = time.monotonic() + 0.2
children = {}
for out in sys.argv[2:]:
    for _ in range(2):
        pid = os.fork()
        if pid == 0:
            time.sleep(max(0.0, start - time.monotonic()))
            try:
                with ResultsTable(out, header(sweep), expected) as table:
                    for number, values in sweep.runs():
                        if number not in table.done:
                            table.append(run_batch(sweep, [(number, values)], names))
            except TableInUse as error:
                os.write(1, f"{out}\t1\t{error}\n".encode())
                os._exit(1)
            os.write(1, f"{out}\t0\t\n".encode())
            os._exit(0)
        children[pid] = out
for pid in children:
    os.waitpid(pid, 0)
"""


def test_two_concurrent_sweeps_on_one_file_never_run_a_run_twice(tmp_path, main):
    sweep = network_sweep(tmp_path, runs=30, updates=400)
    outs = [tmp_path / f"trial{k}.csv" for k in range(10)]
    done = subprocess.run([sys.executable, "-c", DRIVER, str(sweep), *map(str, outs)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    ends = [line.split("\t") for line in done.stdout.splitlines()]
    assert sorted(out for out, _, _ in ends) == sorted(str(out) for out in outs for _ in range(2))
    refused = [(out, message) for out, code, message in ends if code == "1"]
    assert len(refused) >= 1  # the lock was contended
    for out, message in refused:
        assert re.fullmatch(rf"{re.escape(out)}: another sweep is writing it \(process (\d+|unknown), lock .*\); wait for it "
                            r"to end or give another --out", message)
    for out in outs:
        runs = [row["run"] for row in csv.DictReader(out.open())]
        assert sorted(runs, key=int) == [str(n) for n in range(30)]  # every run once
        code, stdout, _ = main("sweep", sweep, "--out", out)
        assert code == 0 and f"30 runs, 30 already in {out}" in stdout


# -- 9. work bounded before it starts ----------------------------------------------------------
@pytest.mark.parametrize("body, message", [
    ("updates = 40\n[random]\nruns = 1000000000000\nseed = 1\n[random.draw]\npotentials = { uniform = [0.0, 1.0] }\n",
     "random.runs = 1000000000000 = 1000000000000 runs; at most 100000 in one sweep"),
    ("updates = 40\n[grid]\n" + "".join(f"{k} = [{', '.join(map(str, v))}]\n" for k, v in
                                       (("r_flexor", range(1, 1001)), ("r_extensor", range(1, 1001)))),
     "grid 1000 x 1000 = 1000000 runs; at most 100000 in one sweep"),
    ("updates = 40\n[grid]\nr_flexor = [1, 2]\n[random]\nruns = 50001\nseed = 1\n[random.draw]\n"
     "potentials = { uniform = [0.0, 1.0] }\n", "grid 2 x random.runs = 50001 = 100002 runs; at most 100000"),
    ("updates = 1000000000000\n[grid]\nr_flexor = [1, 2]\n",
     "updates = 1000000000000: give the updates per run, a whole number 4..1000000"),
])
def test_a_sweep_too_large_is_refused_when_read(tmp_path, main, body, message):
    path = tmp_path / "huge.toml"
    path.write_text(f'network = "{HEXAPOD}"\n' + body)
    code, _, err = main("sweep", path, "--out", tmp_path / "out.csv")
    assert code == 2
    assert only_line(err).startswith(f"obbcpg sweep: {path}: {message}")
    assert not (tmp_path / "out.csv").exists()


def test_a_sweep_at_its_limits_is_accepted(tmp_path):
    from obbcpg.sweep.spec import MAX_RUNS, MAX_UPDATES, load_sweep

    path = tmp_path / "edge.toml"
    path.write_text(f'network = "{HEXAPOD}"\nupdates = {MAX_UPDATES}\n[grid]\nr_flexor = [1, 2]\n[random]\n'
                    f'runs = {MAX_RUNS // 2}\nseed = 1\n[random.draw]\npotentials = {{ uniform = [0.0, 1.0] }}\n')
    sweep = load_sweep(path)
    assert (sweep.count, sweep.updates) == (MAX_RUNS, MAX_UPDATES)


DEEP = "x = " + "[" * 5000 + "]" * 5000 + "\n"


@pytest.mark.parametrize("kind, command", [
    ("scenario", ["run"]), ("scenario", ["check"]), ("sweep", ["sweep"]), ("network", ["gait", "--model"]),
])
@pytest.mark.parametrize("content, message", [
    (DEEP, "tables or arrays nested more than 16 deep"),
    ("x = " + "[" * 17 + "]" * 17 + "\n", "tables or arrays nested more than 16 deep"),
    ("x = " + "{ a = " * 17 + "1" + " }" * 17 + "\n", "tables or arrays nested more than 16 deep"),
    ("a" + ".a" * 20 + " = 1\n", "tables or arrays nested more than 16 deep"),
    ("# " + "x" * (4 * 2**20) + "\n", "over 4 MiB"),
])
def test_a_toml_file_too_deep_or_too_large_is_one_line(tmp_path, main, kind, command, content, message):
    path = tmp_path / "deep.toml"
    path.write_text(content)
    code, _, err = main(*command, path)
    assert code == 2
    assert only_line(err) == f"obbcpg {command[0]}: {path}: not a {kind} file: {message}"


def test_a_manifest_or_leg_file_too_deep_is_one_line(tmp_path):
    from obbcpg.core.legs import load_leg_params
    from obbcpg.fmi.declarations import load_declaration

    (tmp_path / "fmu.toml").write_text(DEEP)
    with pytest.raises(ValueError) as error:
        load_declaration(tmp_path)
    assert str(error.value) == f"{tmp_path / 'fmu.toml'}: not a FMU manifest file: tables or arrays nested more " \
                               f"than 16 deep"
    with pytest.raises(ValueError, match=r"^\S+fmu.toml: not a leg parameter file: tables or arrays nested"):
        load_leg_params(tmp_path / "fmu.toml")


def test_the_shipped_toml_files_are_within_the_nesting_limit():
    from obbcpg.core.files import MAX_TOML_DEPTH, _depth, read_toml

    root = Path(__file__).parents[1]
    files = [*root.glob("scenarios/**/*.toml"), *root.glob("models/*.toml"), *root.glob("fmu_src/**/*.toml")]
    assert len(files) > 10
    assert max(_depth(read_toml(f, "any")) for f in files) <= MAX_TOML_DEPTH // 2


# -- 10. OS errors name the file and the operation ---------------------------------------------
def test_a_full_disk_during_a_run_is_a_failed_run_and_the_earlier_result_is_kept(native_build, tmp_path):
    import resource

    path = scenario(tmp_path, "full.toml", WAVE.replace("stop = 0.5", "stop = 5.0"))
    out = tmp_path / "out"
    assert obbcpg(["run", path, "--fmus", "native", "--out", out], tmp_path)[0] == 0
    kept = (out / "full.csv").read_bytes()
    assert len(kept) > 90_000
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (80_000, 80_000))  # noqa: E731
    env = dict(os.environ, TMPDIR=str(tmp_path / "tmp"))
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "run", str(path), "--fmus", "native", "--out", str(out)],
                          env=env, capture_output=True, text=True, preexec_fn=limit, timeout=300)
    assert done.returncode == 1
    assert only_line(done.stderr) == f"obbcpg run: cannot write {out / 'full.csv'}: File too large (EFBIG)"
    assert (out / "full.csv").read_bytes() == kept and sorted(os.listdir(out)) == ["full.csv", "full.png"]
    assert os.listdir(tmp_path / "tmp") == []


@pytest.mark.parametrize("command, out, message", [
    (["run"], "file", "--out {out}: not a folder; give the folder to write the results into"),
    (["export-ssp"], "folder", "--out {out}: a folder; give the .ssp file to write"),
    (["animate"], "folder", "--out {out}: a folder; give the GIF file to write"),
])
def test_an_out_of_the_wrong_kind_is_bad_input_named_as_such(fmus, tmp_path, main, command, out, message):
    path = scenario(tmp_path, "wave.toml", WAVE)
    target = tmp_path / "target"
    target.mkdir() if out == "folder" else target.write_text("keep")
    args = [path] if command != ["animate"] else [tmp_path / "r.csv", "--scenario", path]
    code, _, err = main(*command, *args, "--out", target)
    assert code == 2
    assert only_line(err) == f"obbcpg {command[0]}: {message.format(out=target)}"
    assert os.listdir(target) == [] if out == "folder" else target.read_text() == "keep"


def test_animate_names_the_file_and_row_of_a_bad_reversibility(fmus, tmp_path, main):
    path = scenario(tmp_path, "wave.toml", WAVE)
    assert main("run", path, "--out", tmp_path / "out")[0] == 0
    result = tmp_path / "out" / "wave.csv"
    rows = list(csv.reader(result.open()))
    column = rows[0].index("cpg.r_flexor_eff")
    rows[21][column] = "2.5"  # data row 21, t = 0.2 s: an update of the 0.1 s period
    result.write_text("".join(",".join(row) + "\n" for row in rows))
    code, _, err = main("animate", result, "--scenario", path)
    assert code == 2
    assert only_line(err) == (f"obbcpg animate: {result}: data row 21 (t = 0.2 s): cpg.r_flexor_eff = 2.5: a "
                              f"reversibility is a whole number >= 1")
    assert sorted(os.listdir(tmp_path / "out")) == ["wave.csv", "wave.png"]


@pytest.mark.parametrize("mapping, message", [
    ("time=obb.v_i", "{result}: mapping time=obb.v_i: column 'time' is the file's time (its first column); map the "
                     "columns of signals"),
    ("obb.v_i=nosuch.thing", "--map obb.v_i=nosuch.thing: 'nosuch.thing' is not a signal of {scenario} (its signals: "
                             "obb.v_i, "),
    ("nosuch=obb.v_i", "{result}: mapping nosuch=obb.v_i: no column 'nosuch' in the file (columns: obb.v_i, "),
])
def test_check_map_names_the_wrong_side(main, mapping, message):
    path = SCENARIOS / "paper_fig2a.toml"
    result = SCENARIOS / "paper_fig2a_ref.csv"
    code, _, err = main("check", path, "--result", result, "--map", mapping)
    assert code == 2
    assert only_line(err).startswith(f"obbcpg check: {message.format(result=result, scenario=path)}")


# -- 11. signals: every command that writes stops on SIGINT and SIGTERM alike -------------------
def stop_when(proc, appeared, signum) -> str:
    """Send `signum` to `proc` once `appeared()` holds; its stderr after it ended."""
    deadline = time.monotonic() + 240
    while not appeared() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    return err


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_animate_stopped_mid_gif_exits_130_and_leaves_no_temporary_file(fmus, tmp_path, main, signum):
    path = scenario(tmp_path, "wave.toml", WAVE.replace("stop = 0.5", "stop = 2.0"))
    out = tmp_path / "out"
    assert main("run", path, "--out", out)[0] == 0
    proc = obbcpg(["animate", out / "wave.csv", "--scenario", path], tmp_path, wait=False)
    err = stop_when(proc, lambda: any(p.name.startswith(".wave.gif.") for p in out.iterdir()), signum)
    assert proc.returncode == 130 and only_line(err) == "obbcpg animate: interrupted", err
    assert sorted(os.listdir(out)) == ["wave.csv", "wave.png"] and os.listdir(tmp_path / "tmp") == []


def test_build_stopped_by_sigterm_says_so_and_leaves_no_partial_fmu(native_build, tmp_path):
    dest = tmp_path / "dest"
    proc = subprocess.Popen([sys.executable, "-m", "obbcpg.cli", "build", "--flavour", "native", "--force",
                             "--build-dir", str(dest)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The first FMU's headers are generated: its compiler runs next, 7 more FMUs after it.
    err = stop_when(proc, lambda: (dest / "native" / "gen").is_dir(), signal.SIGTERM)
    assert proc.returncode == 130 and only_line(err) == "obbcpg build: interrupted", err
    assert [p for p in dest.rglob("*") if p.suffix in (".fmu", ".part") or p.name.startswith(".")] == []
