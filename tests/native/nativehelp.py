"""Helpers of the native FMU tests: running our C host (its fixture is in tests/conftest.py)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path


def run_host(host: Path, plan: str, env_clean: bool = True, valgrind: list[str] | None = None,
             timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the host on a plan; with env_clean under `env -i` (no Python, no PYTHONPATH)."""
    command = ([*valgrind] if valgrind else []) + [str(host)]
    if env_clean:
        command = ["env", "-i"] + command
    return subprocess.run(command, input=plan, capture_output=True, text=True, timeout=timeout)


def valgrind() -> str | None:
    return shutil.which("valgrind")
