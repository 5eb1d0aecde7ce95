"""One builder per build folder (core.files.holding): `obbcpg build` of either flavour builds
holding the folder's lock, a second builder waits for it, and a product replaces the last
one only when it is a whole archive (its fingerprint written after it)."""

from __future__ import annotations

import subprocess
import sys
import time
import zipfile

import pytest

from obbcpg.core import files
from obbcpg.core.files import FOLDER_LOCK, Locked, hold_lock, holding
from obbcpg.fmi import build as fmubuild
from obbcpg.fmi.native import build as fmubuild_native


def _held(folder) -> bool:
    """Whether another holder has `folder`'s lock (a second descriptor's flock is refused)."""
    try:
        fd = hold_lock(folder / FOLDER_LOCK)
    except Locked:
        return True
    files.let_go(folder / FOLDER_LOCK, fd)
    return False


def test_both_flavours_build_holding_the_build_folders_lock(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(fmubuild, "build_fmu", lambda d, dest, force=False: seen.append(_held(dest)) or (dest, True))
    monkeypatch.setattr(fmubuild_native, "build_one", lambda folder, version, force, out, root, cross:
                        seen.append(_held(out)) or None)
    monkeypatch.setattr(fmubuild_native, "engines", lambda declaration: [])
    fmubuild.build(["ObbCpg"], tmp_path)
    fmubuild_native.build_native(["ObbCpg"], out_root=tmp_path / "native")
    assert seen == [True, True, True]  # ObbCpg.fmu; then FMI 2 and FMI 3
    assert not (tmp_path / FOLDER_LOCK).exists() and not (tmp_path / "native" / FOLDER_LOCK).exists()


def test_a_second_builder_waits_for_the_first(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", f"""
import sys, time
from pathlib import Path
from obbcpg.core.files import holding
with holding(Path({str(tmp_path)!r})):
    print("holding", flush=True)
    time.sleep(0.5)
    print(time.monotonic(), flush=True)
"""], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline() == "holding\n"
    with holding(tmp_path):
        entered = time.monotonic()
    released = float(holder.stdout.readline())
    assert holder.wait() == 0 and entered >= released


DAMAGED_REBUILD = """
import sys, zipfile
from pathlib import Path
from obbcpg.fmi import build

dest = Path(sys.argv[1])
build.build(["ObbCpg"], dest)
before = (dest / "ObbCpg.fmu").read_bytes()
real = zipfile.ZipFile.write

def damage(self, filename, arcname=None, *args, **kwargs):  # pythonfmu's zip cut short at its last member
    real(self, filename, arcname, *args, **kwargs)
    self.fp.seek(-8, 1)
    self.fp.write(b"\\0" * 8)

zipfile.ZipFile.write = damage
try:
    build.build(["ObbCpg"], dest, force=True)
except ValueError as error:
    print("refused:", error)
print("kept" if (dest / "ObbCpg.fmu").read_bytes() == before else "replaced")
"""


def test_a_damaged_product_never_replaces_the_last_fmu(tmp_path):
    # In a fresh interpreter: pythonfmu's builder must not meet an FMU already run in this process.
    done = subprocess.run([sys.executable, "-c", DAMAGED_REBUILD, str(tmp_path)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    refused, kept = done.stdout.splitlines()[-2:]
    assert refused.startswith("refused:") and ("damaged" in refused or "not a whole zip archive" in refused)
    assert kept == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ObbCpg.fmu"]  # no partial, no lock left
