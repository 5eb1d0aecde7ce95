"""Shared test set-up.

The FMUs are built once per session, by `obbcpg build` in a separate process, into a
temporary folder (never the checkout's build/): the `fmus` fixture. Beside that folder
sits a copy of scenarios/ -- scenario files and reference traces -- so that a scenario's
`fmu = "../build/X.fmu"` names the session's FMU. Tests read scenarios from SCENARIOS.
The whole folder is removed when the session ends.
"""

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from obbcpg.paths import REPO
from obbcpg.paths import SCENARIOS as COMMITTED_SCENARIOS

WORK = Path(tempfile.mkdtemp(prefix="obbcpg-tests-"))
BUILT = WORK / "build"  #: the session's FMUs
SCENARIOS = WORK / "scenarios"  #: copies of scenarios/, whose ../build/ is BUILT
shutil.copytree(COMMITTED_SCENARIOS, SCENARIOS)

__all__ = ["REPO", "BUILT", "SCENARIOS", "COMMITTED_SCENARIOS"]


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(WORK, ignore_errors=True)


@pytest.fixture(scope="session")
def fmus() -> dict[str, Path]:
    """Build every FMU of fmu_src/ into BUILT; model name -> path."""
    done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "--dest", str(BUILT)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return {p.stem: p for p in sorted(BUILT.glob("*.fmu"))}
