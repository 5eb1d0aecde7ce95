"""What every FMU's modelDescription says about itself, in both flavours (Python: FMI 2;
native: FMI 2 and 3): the default experiment of its manifest (so that a bare
`fmpy simulate X.fmu` makes a meaningful run), when it was generated, and by which tool
and version."""

import subprocess
import sys
from datetime import datetime, timedelta, timezone
from importlib.metadata import version
from pathlib import Path

import pytest
from fmpy import read_model_description

from obbcpg.fmi.declarations import load_declaration
from obbcpg.paths import FMU_SRC

from conftest import BUILT, NATIVE_NAMES  # noqa: E402

FMPY = Path(sys.executable).parent / "fmpy"
#: (model, flavour) -> the FMU's path in the session's build
FLAVOURS = {"python": "{name}.fmu", "fmi2": "native/fmi2/{name}.fmu", "fmi3": "native/fmi3/{name}.fmu"}
CASES = [(name, flavour) for name in NATIVE_NAMES for flavour in FLAVOURS]
#: the manifests' default experiments, (start, stop, step) in s
EXPECTED = {"ObbCpg": (0.0, 60.0, 1.0), "HexapodCpg": (0.0, 20.0, 0.1), "QuadrupedCpg": (0.0, 20.0, 0.1),
            "LegDynamics": (0.0, 5.0, 0.01), "SignalTable": None}  # a table's manifest names none


@pytest.fixture(scope="module")
def built(fmus, native_build) -> Path:
    return BUILT


@pytest.mark.parametrize("name, flavour", CASES, ids=[f"{n}-{f}" for n, f in CASES])
def test_default_experiment_generation_time_and_tool(built, name, flavour):
    md = read_model_description(str(built / FLAVOURS[flavour].format(name=name)))
    assert load_declaration(FMU_SRC / name).default_experiment == EXPECTED[name]
    experiment = md.defaultExperiment
    if EXPECTED[name] is None:
        assert experiment is None
    else:
        assert (float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)) == EXPECTED[name]
    made = datetime.fromisoformat(md.generationDateAndTime.replace("Z", "+00:00"))
    assert timedelta(0) <= datetime.now(timezone.utc) - made < timedelta(hours=12)  # written by this session's build
    kind = "Python flavour, pythonfmu 0.7.0" if flavour == "python" else "native flavour, C"
    assert md.generationTool == f"obbcpg {version('obbcpg')} ({kind})"


def test_a_bare_fmpy_simulate_runs_the_default_experiment_without_a_warning(built, tmp_path):
    out = tmp_path / "run.csv"
    done = subprocess.run([str(FMPY), "simulate", str(built / "native" / "fmi3" / "HexapodCpg.fmu"),
                           "--output-file", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout == "" and done.stderr == ""
    times = [float(line.split(",")[0]) for line in out.read_text().splitlines()[1:]]
    assert len(times) == 201 and times[0] == 0.0 and times[-1] == 20.0  # 0..20 s every 0.1 s


@pytest.mark.parametrize("table, message", [
    ("stop = 1.0\nstep = 1.5", "start = 0.0, stop = 1.0, step = 1.5: need start < stop and 0 < step <= stop - start"),
    ("start = 2.0\nstop = 2.0\nstep = 0.1", "start = 2.0, stop = 2.0, step = 0.1: need start < stop"),
    ("stop = 1.0\nstep = 0", "step = 0.0: need start < stop and 0 < step"),
    ("stop = 1.0", "step = None: must be a finite number of seconds"),
    ("stop = inf\nstep = 1.0", "stop = inf: must be a finite number of seconds"),
    ("stop = 1.0\nstep = 0.5\ntolerance = 1e-6", "must be a table of start, stop and step (s)"),
])
def test_a_default_experiment_is_checked(tmp_path, table, message):
    folder = tmp_path / "fmu_src" / "Tiny"
    folder.mkdir(parents=True)
    (folder / "fmu.toml").write_text(f'model_name = "Tiny"\nkind = "obb"\n[default_experiment]\n{table}\n')
    with pytest.raises(ValueError) as raised:
        load_declaration(folder)
    assert str(raised.value).startswith(f"{folder / 'fmu.toml'} default_experiment: ")
    assert message in str(raised.value)


def test_a_default_experiment_of_one_step_is_accepted(tmp_path):
    folder = tmp_path / "fmu_src" / "Tiny"
    folder.mkdir(parents=True)
    (folder / "fmu.toml").write_text('model_name = "Tiny"\nkind = "obb"\n[default_experiment]\nstop = 1\nstep = 1\n')
    assert load_declaration(folder).default_experiment == (0.0, 1.0, 1.0)
