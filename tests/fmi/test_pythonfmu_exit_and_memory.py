"""The Python-flavour FMUs outside and inside a Python host: clean process exit, resident
memory per instantiate/free cycle, valgrind's verdict (docs/internals.md), a missing numpy
(docs/fmus.md, "Hosts without Python").

The C host (fmi2_c_host.c, compiled here) has no Python of its own: libpython comes from
LD_PRELOAD or from the host's dlopen(RTLD_GLOBAL), numpy from PYTHONPATH. PYTHONMALLOC=malloc
puts the memory of pythonfmu's released interpreter guard in glibc's free lists, where a
second release corrupts them: without pythonfmu_fixes.release_state_at_exit almost every run
aborts at exit ('free(): corrupted unsorted chunks', rc -6) for ObbCpg, HexapodCpg, LegDynamics.
"""

import json
import os
import re
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import fmpy
import numpy
import pytest

from conftest import SCENARIOS

HERE = Path(__file__).parent
PYTHON_FMUS = ["ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics"]
LIBPYTHON = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))
NUMPY_SITE = str(Path(numpy.__file__).parents[1])
#: A scenario run after the cycles, in the same process, for each FMU (one that uses it).
SCENARIO_OF = {"ObbCpg": "paper_fig2a", "HexapodCpg": "hexapod_wave", "QuadrupedCpg": "quadruped_walk_trot",
               "LegDynamics": "hexapod_wave"}
#: Resident-memory growth allowed per instantiate/free cycle after warm-up. Measured with
#: fmpy: 1.25-1.78 KiB, 1.99-2.15 KiB since the FMUs import the kind registry and the body
#: protocol (before the entry-module design: 5-16.7 KiB); what remains is kept by pythonfmu
#: 0.7.0's PySlaveInstance constructor and grows by about 0.2 KiB with each module the FMU
#: imports (docs/internals.md, "Memory per instance").
KIB_PER_CYCLE = 2.5


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> Path:
    include = Path(fmpy.__file__).parent / "c-code"
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_c_host"
    subprocess.run(["gcc", "-O1", "-Wall", "-o", str(exe), str(HERE / "fmi2_c_host.c"), f"-I{include}", "-ldl"],
                   check=True)
    return exe


def _host_args(c_host: Path, fmu: Path, where: Path) -> list[str]:
    """The C host's command line for one FMU unpacked into `where`."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(where)
    md = fmpy.read_model_description(str(fmu))
    so = where / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    return [str(c_host), str(so), md.guid, f"file://{where / 'resources'}"]


@pytest.mark.parametrize("mode", ["LD_PRELOAD", "CHOST_DLOPEN"])
def test_a_plain_c_host_exits_cleanly_5_times_of_5_per_fmu(fmus, c_host, tmp_path, mode):
    """25 runs per way of providing libpython, spread over the five FMUs (5 each)."""
    names = PYTHON_FMUS + ["SignalTable"]
    commands = {name: _host_args(c_host, fmus[name], tmp_path / name) for name in names}
    env = {mode: LIBPYTHON, "PYTHONPATH": NUMPY_SITE, "PYTHONMALLOC": "malloc"}
    codes = {name: [subprocess.run(commands[name], env=env, capture_output=True).returncode for _ in range(5)]
             for name in names}
    assert codes == {name: [0] * 5 for name in names}


@pytest.mark.parametrize("name", PYTHON_FMUS)
def test_a_thousand_cycles_then_a_scenario_in_one_process_exit_cleanly_and_keep_little_memory(fmus, name, tmp_path):
    env = dict(os.environ, TMPDIR=str(tmp_path))
    scenario = SCENARIOS / f"{SCENARIO_OF[name]}.toml"
    done = subprocess.run([sys.executable, str(HERE / "fmpy_cycles.py"), str(fmus[name]), "1000", "50", str(scenario)],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr  # an abort at exit is -6
    rss = json.loads(done.stdout.splitlines()[-1])
    assert rss["check"] == 0, done.stdout  # the scenario after the cycles matches its reference
    assert rss["kib_per_cycle"] < KIB_PER_CYCLE, rss
    assert list(tmp_path.iterdir()) == []  # fmpy's unpacked copies are gone


@pytest.mark.parametrize("name", ["ObbCpg", "SignalTable"])
def test_valgrind_finds_no_invalid_access_but_the_dynamic_loaders(fmus, c_host, tmp_path, name):
    """One run in the C host. The only invalid reads left are ld.so's strncmp in is_dst
    (word-wise reads past a string end, a known false positive); before the fix, pythonfmu's
    finalizePythonInterpreter read a freed block at exit (in SignalTable.so too, when the
    SSP packages carried a plain pythonfmu SignalTable)."""
    env = {"LD_PRELOAD": LIBPYTHON, "PYTHONPATH": NUMPY_SITE, "PYTHONMALLOC": "malloc"}
    done = subprocess.run(["valgrind", "--num-callers=8", *_host_args(c_host, fmus[name], tmp_path)],
                          env=env, capture_output=True, text=True)
    invalid = [block for block in re.split(r"\n==\d+== *\n", done.stderr)  # valgrind's blank lines
               if "Invalid" in block and "is_dst (dl-load.c" not in block]
    assert invalid == [] and done.returncode == 0, "".join(invalid)[:3000]


def test_without_numpy_instantiation_is_refused_in_one_line(fmus, c_host, tmp_path):
    empty = tmp_path / "site"
    empty.mkdir()
    done = subprocess.run(_host_args(c_host, fmus["ObbCpg"], tmp_path / "fmu"), capture_output=True, text=True,
                          env={"LD_PRELOAD": LIBPYTHON, "PYTHONPATH": str(empty), "CHOST_EXPECT_FAIL": "1"})
    assert done.returncode == 0, done.stderr  # fmi2Instantiate returned NULL; no crash, a clean exit
    assert "fmi2Instantiate returned NULL" in done.stderr
    ours = [line for line in done.stderr.splitlines() if "cannot start" in line]
    assert len(ours) == 1, done.stderr
    assert "ObbCpg.fmu cannot start: No module named 'numpy'; it needs numpy >= 2.0" in ours[0], ours
