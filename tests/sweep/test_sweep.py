"""Sweeps: the file checks, the rows, resuming, and Dask -- a worker killed mid-sweep, and
a scheduler and worker started separately, in another folder."""

import csv
import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import BUILT, COMMITTED_SCENARIOS, SCENARIOS
from obbcpg.cli import main
from obbcpg.sweep.engine import execute, execute_serial
from obbcpg.analysis.segments import format_summary, segment_reports
from obbcpg.cosim.master import Master
from obbcpg.sweep.runner import TIME_FIELDS, header, names_for, run_one
from obbcpg.sweep.spec import load_sweep, run_scenario_for
from obbcpg.sweep.table import ResultsTable, read_rows

#: The hexapod CPG alone, 30 s at its update period: 300 updates per run.
CPG_ONLY = f"""
description = "hexapod CPG alone"
[experiment]
stop = 30.0
step = 0.1
[instances.cpg]
fmu = "{BUILT / 'HexapodCpg.fmu'}"
parameters = {{ s_flexor = false, s_extensor = false, dr_flexor = 0, dr_extensor = 0 }}
"""

#: 5 x 2 x 2 = 20 co-simulations; r_extensor = 0 is refused by the FMU: 10 failed rows.
GRID = """
description = "grid over the CPG alone"
scenario = "cpg.toml"
[grid]
"cpg.r_flexor" = [1, 2, 3, 4, 5]
"cpg.gait" = ["wave", "tripod"]
"cpg.r_extensor" = [1, 0]
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture
def grid(fmus, tmp_path):
    write(tmp_path, "cpg.toml", CPG_ONLY)
    return load_sweep(write(tmp_path, "grid.toml", GRID))


def table_for(sweep, path) -> ResultsTable:
    return ResultsTable(path, header(sweep), {n: [n] + sweep.cells(v) for n, v in sweep.runs()})


def comparable(path: Path) -> list[dict]:
    """The rows without their wall time (the one column that differs from run to run)."""
    return [{k: v for k, v in row.items() if k not in TIME_FIELDS} for row in read_rows(path)]


@pytest.fixture
def serial(grid, tmp_path) -> Path:
    path = tmp_path / "serial.csv"
    execute_serial(grid, table_for(grid, path))
    return path


# -- rows ------------------------------------------------------------------------------------
def test_rows_name_the_gait_and_failed_runs_carry_the_fmus_error(grid, serial):
    rows = {int(r["run"]): r for r in read_rows(serial)}
    assert sorted(rows) == list(range(20))
    # Run numbers: grid cell first (r_flexor, gait, r_extensor, the last varying fastest).
    wave, first = rows[4 * 4], rows[0]
    assert (wave["cpg.r_flexor"], wave["cpg.gait"], wave["cpg.r_extensor"]) == ("5", "wave", "1")
    assert (wave["s0.gait"], wave["s0.period"], wave["s0.duty"], wave["s0.deadlock"]) == ("wave", "6", "5/6", "no")
    assert wave["s0.swing_groups"] == "{L3} {L2} {L1} {R3} {R2} {R1}" and wave["s0.silent"] == "0"
    assert (first["cpg.r_flexor"], first["cpg.gait"], first["cpg.r_extensor"]) == ("1", "wave", "1")
    failed = [r for r in rows.values() if r["status"] == "failed"]
    assert sorted(int(r["run"]) for r in failed) == [1, 3, 5, 7, 9, 11, 13, 15, 17, 19]
    assert all(r["cpg.r_extensor"] == "0" for r in failed)
    assert failed[0]["error"] == ("cpg: fmi2DoStep in the step from t = 0 s returned discard: HexapodCpg 'cpg': "
                                  "reversibility.extensor = 0: a reversibility must be >= 1; initialisation refused; "
                                  "no step is possible")
    assert failed[0]["s0.gait"] == ""
    assert all(r["status"] == "ok" and r["error"] == "" for r in rows.values() if r["cpg.r_extensor"] == "1")


def test_a_sweep_row_holds_what_run_reports_for_the_segment(fmus, tmp_path):
    """The wave preset under r_flexor = 1 walks into the tripod. `obbcpg run` reads the gait off
    the legs' contacts: converged after 14 updates, {L1,L3,R2} swinging first; the row must say
    the same (the runner once read it off the CPG's commands by a rule of its own: 15 updates,
    {L2,R1,R3} first)."""
    write(tmp_path, "wave.toml", (SCENARIOS / "hexapod_wave.toml").read_text().replace("stop = 20.0", "stop = 6.0"))
    sweep = load_sweep(write(tmp_path, "one.toml", 'description = "one run"\nscenario = "wave.toml"\n'
                                                   '[grid]\n"cpg.r_flexor" = [1]\n'))
    [(number, values)] = sweep.runs()
    row = dict(zip(header(sweep), run_one(sweep, number, values, names_for(sweep))))
    with Master(run_scenario_for(sweep.scenario, values), log=None) as master:
        result = master.run()
    [report] = segment_reports(result)
    printed = format_summary(result, [report]).splitlines()[-1]  # the segment's line of `obbcpg run`
    assert row["status"] == "ok" and row["s0.gait"] == "tripod" and row["s0.deadlock"] == "no"
    assert f" {row['s0.period']} upd = " in printed and f"  {row['s0.duty']}  " in printed
    assert f"  {row['s0.swing_groups']}  " in printed
    assert f"  {row['s0.mean_speed']:.4f}  " in printed and f"  {1000 * row['s0.min_margin']:.2f}  " in printed
    assert (row["s0.period"], row["s0.convergence"]) == (report.gait.period, report.gait.convergence) == (2, 14)
    assert row["s0.swing_groups"] == "{L1,L3,R2} {L2,R1,R3}" and row["s0.silent"] == report.silent
    assert (row["s0.mean_speed"], row["s0.min_margin"]) == (report.mean_speed, report.min_margin)


def test_network_base_gives_the_presets_gaits(tmp_path):
    text = """
network = "{models}"
updates = 60
[grid]
r_flexor = [5, 1]
gait = ["wave", "tripod"]
""".format(models=Path(__file__).parents[2] / "models" / "hexapod.toml")
    sweep = load_sweep(write(tmp_path, "net.toml", text))
    path = tmp_path / "net.csv"
    execute_serial(sweep, table_for(sweep, path))
    got = {(r["r_flexor"], r["gait"]): (r["s0.gait"], r["s0.period"], r["s0.duty"]) for r in read_rows(path)}
    assert got[("5", "wave")] == ("wave", "6", "5/6")
    assert got[("1", "tripod")] == ("tripod", "2", "1/2")


def test_random_draws_repeat_with_the_seed_and_each_cell_gets_the_same(tmp_path):
    text = """
network = "{models}"
updates = 40
[grid]
r_flexor = [5, 1]
[random]
runs = 3
seed = {seed}
[random.draw]
potentials = {{ uniform = [0.25, 0.75] }}
"""
    models = Path(__file__).parents[2] / "models" / "hexapod.toml"
    a = load_sweep(write(tmp_path, "a.toml", text.format(models=models, seed=7))).runs()
    b = load_sweep(write(tmp_path, "b.toml", text.format(models=models, seed=7))).runs()
    c = load_sweep(write(tmp_path, "c.toml", text.format(models=models, seed=8))).runs()
    assert a == b and a != c and len(a) == 6
    assert [v["potentials"] for _, v in a[:3]] == [v["potentials"] for _, v in a[3:]]
    for _, v in a:
        assert all(m_a + m_b == 1 and 0.25 <= m_a <= 0.75 for m_a, m_b in v["potentials"])


# -- resuming ----------------------------------------------------------------------------------
def test_resume_computes_only_the_missing_runs(grid, serial, tmp_path):
    lines = serial.read_text().splitlines(keepends=True)
    path = tmp_path / "crashed.csv"
    path.write_text("".join(lines[:4]) + lines[4][:10])  # 3 rows, then a row cut short by a crash
    with table_for(grid, path) as table:
        assert len(table.done) == 3
        outcome = execute_serial(grid, table)
    assert (outcome.computed, outcome.skipped) == (17, 3)
    runs = [row["run"] for row in read_rows(path)]
    assert sorted(runs, key=int) == [str(n) for n in range(20)]
    assert comparable(path) == comparable(serial)
    assert execute_serial(grid, table_for(grid, path)).computed == 0


def test_resume_refuses_a_file_of_a_changed_sweep(grid, serial, tmp_path):
    changed = load_sweep(write(tmp_path, "changed.toml", GRID.replace("[1, 2, 3, 4, 5]", "[1, 2, 3, 4, 6]")))
    with pytest.raises(ValueError, match=r"serial.csv: line 18 \(run 16\) does not match this sweep's run"):
        table_for(changed, serial)


# -- bad sweep files ---------------------------------------------------------------------------
@pytest.mark.parametrize("text, message", [
    (GRID.replace('"cpg.gait"', '"cpg.giat"'), r"grid.toml: grid.cpg.giat\[0\]: HexapodCpg \(cpg\) has no variable "
                                               r"'giat' \(did you mean 'gait'\?\)"),
    (GRID.replace('["wave", "tripod"]', '["wave", "trot"]'), r"grid.cpg.gait\[1\] = 'trot': no preset of HexapodCpg"),
    (GRID.replace("[1, 2, 3, 4, 5]", "[1, 2.5]"), r"grid.cpg.r_flexor\[1\] = 2.5: cpg.r_flexor is Integer"),
    (GRID.replace('"cpg.r_flexor"', '"cpg.flexor_L1"'), r"cpg.flexor_L1 is output; only parameters and inputs"),
    (GRID.replace("[1, 2, 3, 4, 5]", "[]"), r"grid.cpg.r_flexor = \[\]: give a non-empty list"),
    (GRID.replace('scenario = "cpg.toml"', 'scenario = "nope.toml"'), r"scenario = 'nope.toml': no such file"),
    (GRID.replace('scenario = "cpg.toml"', ""), r"give the base: scenario = FILE"),
    (GRID + "[random]\nruns = 0\nseed = 1\n", r"random.runs = 0: give the number of draws"),
    (GRID + '[random]\nruns = 2\nseed = 1\n[random.draw]\n"cpg.update_period" = { normal = [0, 1] }\n',
     r"random.draw.cpg.update_period = \{'normal': \[0, 1\]\}: write \{ uniform"),
    (GRID + '[plot]\nkind = "gait_map"\nx = "cpg.update_period"\ny = "cpg.r_flexor"\n',
     r"plot.x = 'cpg.update_period': must name a swept axis"),
])
def test_bad_sweep_files_are_one_line_errors_before_any_run(fmus, tmp_path, capsys, text, message):
    write(tmp_path, "cpg.toml", CPG_ONLY)
    path = write(tmp_path, "grid.toml", text)
    out = tmp_path / "out.csv"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("obbcpg sweep: ")
    assert __import__("re").search(message, err), err
    assert not out.exists()


# -- Dask --------------------------------------------------------------------------------------
def test_a_worker_killed_mid_sweep_loses_no_run_and_repeats_none(grid, serial, tmp_path):
    path = tmp_path / "dask.csv"
    table = table_for(grid, path)
    killed = []

    def kill_one(client, rows):
        if not killed:
            pids = client.run(os.getpid)
            assert len(table.done) < grid.count  # mid-sweep
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    outcome = execute(grid, table, workers=2, batch=1, on_rows=kill_one)
    assert killed and outcome.computed == 20
    runs = [row["run"] for row in read_rows(path)]
    assert sorted(runs, key=int) == [str(n) for n in range(20)]  # every run, once
    assert comparable(path) == comparable(serial)


def test_sweep_on_a_separately_started_scheduler_and_worker(grid, serial, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    worker_tmp = elsewhere / "tmp"
    worker_tmp.mkdir(parents=True)
    address_file = elsewhere / "scheduler.json"
    worker_cache = elsewhere / "cache"
    env = dict(os.environ, TMPDIR=str(worker_tmp), OBBCPG_CACHE_DIR=str(worker_cache))
    common = dict(cwd=elsewhere, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                  start_new_session=True)
    scheduler = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(address_file)], **common)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = __import__("json").loads(address_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nthreads", "1",
                                   "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"], **common)
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=60)
        path = tmp_path / "remote.csv"
        digest = hashlib.sha256(grid.scenario.instances["cpg"].fmu.read_bytes()).hexdigest()
        seen = []  # the FMU reached the worker as bytes, kept under its hash in the worker's private cache
        outcome = execute(grid, table_for(grid, path), scheduler=address, batch=4,
                          on_rows=lambda client, rows: seen.extend(worker_cache.glob(f"fmus/worker-*/{digest}.fmu")))
        assert outcome.computed == 20 and outcome.workers == 1
        assert comparable(path) == comparable(serial)
        assert seen and not any((worker_cache / "fmus").iterdir())  # and removed when the sweep ended
        assert not any(worker_tmp.glob("obbcpg-fmus*"))
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in (worker, scheduler):
            if proc is not None:
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()


def test_cli_sweep_exits_1_when_runs_failed_and_draws_the_picture(grid, tmp_path, capsys):
    path = write(tmp_path, "grid.toml", GRID + '[plot]\nkind = "gait_map"\nx = "cpg.r_extensor"\ny = "cpg.r_flexor"\n'
                                              'panels = "cpg.gait"\n')
    out = tmp_path / "cli.csv"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 1
    captured = capsys.readouterr()
    assert "10 of 20 runs failed" in captured.err
    assert (tmp_path / "cli.png").stat().st_size > 10_000
    with out.open() as stream:
        assert len(list(csv.reader(stream))) == 21


def test_the_shipped_sweeps_load_with_their_run_counts(fmus):
    gait_map = load_sweep(SCENARIOS / "sweeps" / "gait_map.toml")
    initial = load_sweep(COMMITTED_SCENARIOS / "sweeps" / "initial_states.toml")  # no FMU; reads models/
    assert (gait_map.count, len(gait_map.runs())) == (240, 240)
    assert (initial.count, initial.draws, len(initial.parameter_columns())) == (2000, 1000, 1 + 13)


def test_a_sweep_runs_the_flavour_asked_for_with_the_rows_of_the_python_flavour(grid, serial, native_build, tmp_path):
    native = load_sweep(grid.path, fmus="native-fmi3")
    assert {i.fmi_version for i in native.scenario.instances.values()} == {3}
    assert {i.fmi_version for i in grid.scenario.instances.values()} == {2}
    path = tmp_path / "native.csv"
    execute_serial(native, table_for(native, path))
    # The CPG alone: discrete outputs, the same gaits and the same runs refused (in FMI 3's words).
    for field in ("run", "s0.gait", "s0.period", "status"):
        assert [r[field] for r in comparable(path)] == [r[field] for r in comparable(serial)], field
    assert all(float(r["setup_s"]) > 0 and float(r["stepping_s"]) > 0 for r in read_rows(path) if r["status"] == "ok")


def test_ctrl_c_stops_the_sweep_and_keeps_the_rows_written(tmp_path):
    text = """
network = "{models}"
updates = 400
[random]
runs = 20000
seed = 1
[random.draw]
potentials = {{ uniform = [0.0, 1.0] }}
""".format(models=Path(__file__).parents[2] / "models" / "hexapod.toml")
    path = write(tmp_path, "many.toml", text)
    out = tmp_path / "many.csv"
    proc = subprocess.Popen([sys.executable, "-m", "obbcpg.cli", "sweep", str(path), "--out", str(out), "--workers", "1",
                             "--batch", "20"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while (not out.exists() or out.read_text().count("\n") < 2) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    runs = [row["run"] for row in read_rows(out)]
    assert 0 < len(runs) < 20000 and len(set(runs)) == len(runs)
    assert f"interrupted; {len(runs)} of 20000 rows kept in {out}" in stderr
    assert stderr.count("interrupted") == 1  # one line, not that and "obbcpg sweep: interrupted"
