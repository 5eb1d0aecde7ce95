"""Long and heavy runs (issue 35): a run's and a sweep's memory bounded before they start
(cosim.memory: what the machine has available), a run of 1e9 steps holding no list per step,
SIGTERM during MuJoCo steps of the most work a step may do stopping within seconds (exit 130,
one line, nothing left in TMPDIR)."""

from __future__ import annotations

import os
import re
import signal
import time

import pytest

from obbcpg.cosim import memory
from obbcpg.cosim.master import Master
from obbcpg.cosim.scenario import load_scenario
from obbcpg.paths import MODELS
from obbcpg.sweep.spec import load_sweep

from conftest import SCENARIOS  # noqa: E402
from test_hostile import WAVE, obbcpg, only_line, scenario  # noqa: E402


def _rss(pid: int) -> int:
    """Resident memory of a process (bytes)."""
    with open(f"/proc/{pid}/status") as status:
        return next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmRSS:"))


def _when_stepping(proc, tmpdir, settle: float) -> None:
    """Wait until `proc` has extracted its FMUs (a folder in tmpdir), then `settle` s more."""
    deadline = time.monotonic() + 120
    while not any(tmpdir.iterdir()) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(settle)


def test_a_record_beyond_the_memory_available_is_refused_in_one_line(fmus, tmp_path, monkeypatch):
    path = scenario(tmp_path, "wave.toml", WAVE)
    monkeypatch.setattr(memory, "available", lambda: 10_000)
    with pytest.raises(ValueError) as refused:  # was: accepted by the 2 GiB check, then a MemoryError
        load_scenario(path)
    assert re.fullmatch(rf"{re.escape(str(path))}: record: 51 rows of \d+ variables need [\d.e-]+ GiB \(\d+ bytes\); "
                        r"the machine has 9.31e-06 GiB available \(record fewer variables or a longer "
                        r"record.interval\)", str(refused.value))


def test_the_master_checks_its_exact_record_before_the_first_step(fmus, tmp_path, monkeypatch):
    s = load_scenario(scenario(tmp_path, "wave.toml", WAVE))
    monkeypatch.setattr(memory, "available", lambda: 10_000)
    with Master(s, log=None) as master:
        with pytest.raises(ValueError, match=r"the record, 51 rows of \d+ variables \(and \d+ values copied per "
                                             r"row\) need .* GiB .*; the machine has 9.31e-06 GiB available"):
            master.run()
        assert master.result is None


def test_a_sweep_beyond_the_memory_available_is_refused_in_one_line(fmus, tmp_path, monkeypatch):
    path = tmp_path / "many.toml"
    path.write_text(f'network = "{MODELS / "hexapod.toml"}"\nupdates = 40\n'
                    "[random]\nruns = 1000\nseed = 1\n[random.draw]\npotentials = { uniform = [0.0, 1.0] }\n")
    assert load_sweep(path).count == 1000
    monkeypatch.setattr(memory, "available", lambda: 10**5)
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}: 1000 runs x \d+ columns need .* GiB \(\d+ "
                                         r"bytes\); the machine has 9.31e-05 GiB available \(fewer runs or fewer "
                                         r"swept values\)$"):
        load_sweep(path)


def test_a_billion_steps_hold_no_list_per_step_and_sigterm_prints_one_line(fmus, tmp_path):
    text = WAVE.replace("stop = 0.5", "stop = 10000000.0").replace("step = 0.01", "step = 0.01\n")
    text = re.sub(r"\[record\].*", '[record]\nvariables = ["cpg.flexor_L1"]\ninterval = 10000000.0\n', text,
                  flags=re.S)
    path = scenario(tmp_path, "long.toml", text)  # 1e9 steps, two rows
    tmpdir = tmp_path / "tmp"
    proc = obbcpg(["run", path, "--out", tmp_path / "out", "--no-plots"], tmp_path, wait=False)
    _when_stepping(proc, tmpdir, 2.0)
    rss = _rss(proc.pid)  # was 2.7 GB: a list of every 50th step
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and time.monotonic() - sent < 5
    assert rss < 400 * 2**20, rss
    assert re.fullmatch(r"obbcpg run: interrupted; rows up to t = 0 s in .*long.csv", only_line(err))  # was 2 lines
    assert os.listdir(tmpdir) == []


@pytest.mark.parametrize("flavour", ["python", "native"])
def test_sigterm_during_the_heaviest_mujoco_steps_stops_within_seconds(fmus, native_build, tmp_path, flavour):
    """The Python loop looks at a noted signal before every step; the C kernel returns every
    MAX_CALL_SECONDS (it stepped 500 steps per call: minutes of these)."""
    if flavour == "native" and not (native_build / "fmi2" / "MujocoHexapod.fmu").exists():
        pytest.skip("MujocoHexapod was not built natively: no mujoco wheel")
    text = (SCENARIOS / "mujoco_wave.toml").read_text().replace(
        'fmu = "MujocoHexapod"',
        'fmu = "MujocoHexapod"\nparameters = { physics_step = 0.0001, solver_iterations = 1000, solver_tolerance = 0.0 }')
    path = scenario(tmp_path, "heavy.toml", text)  # 100 x 1000 = 1e5 work per step: the bound, ~0.5 s a step
    tmpdir = tmp_path / "tmp"
    proc = obbcpg(["run", path, "--out", tmp_path / "out", "--no-plots", "--fmus", flavour], tmp_path, wait=False)
    _when_stepping(proc, tmpdir, 3.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)  # was: only SIGKILL stopped it, its folders left
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and time.monotonic() - sent < 4, err
    assert only_line(err).startswith("obbcpg run: interrupted")
    assert os.listdir(tmpdir) == []
