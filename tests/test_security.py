"""A local attacker and a hostile archive (issue 35): what the package loads as code lives in
the user's private cache, which is refused when another user could have written it; an FMU
is extracted only within bounds, and a damaged one is one line.

Where the tests run as root, "another user" is uid 65534 (nobody): files are planted and
chowned to it. Cases that load planted or damaged binaries run `obbcpg` (or Python) in a
subprocess.
"""

import hashlib
import os
import re
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from obbcpg.cosim import kernel
from obbcpg.paths import BUILD_DIR_VARIABLE, CACHE_DIR_VARIABLE, NotPrivate, check_private, private_cache

from conftest import BUILT, SCENARIOS

FIG3 = (SCENARIOS / "paper_fig3.toml").read_text()
NOBODY = 65534
#: The hexapod CPG alone, two runs of a sweep over it.
CPG = (f'description = "hexapod CPG alone"\n[experiment]\nstop = 1.0\nstep = 0.1\n[instances.cpg]\n'
       f'fmu = "{BUILT / "HexapodCpg.fmu"}"\n'
       'parameters = { s_flexor = false, s_extensor = false, dr_flexor = 0, dr_extensor = 0 }\n')
SWEEP = 'description = "two runs"\nscenario = "cpg.toml"\n[grid]\n"cpg.r_flexor" = [1, 2]\n'


def run(args, cwd: Path, **env) -> tuple[int, str]:
    """(exit code, stderr) of `python ARGS` in `cwd`, the environment changed by `env` (None: unset)."""
    environment = {k: v for k, v in {**os.environ, **env}.items() if v is not None}
    done = subprocess.run([sys.executable, *map(str, args)], cwd=cwd, env=environment, capture_output=True,
                          text=True, timeout=300)
    assert "Traceback" not in done.stderr, done.stderr
    return done.returncode, done.stderr


def one_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line and not line.startswith(("[", "warning: "))]
    assert len(lines) == 1, stderr
    return lines[0]


def owned_by_another(path: Path, needed: bool = True) -> None:
    """Make `path` another user's: chown to nobody as root; else skip the test (`needed`) or leave it."""
    if os.geteuid() == 0:
        os.chown(path, NOBODY, NOBODY, follow_symlinks=False)
    elif needed:
        pytest.skip("planting as another user needs root")


# -- the private cache -------------------------------------------------------------------------
def test_the_private_cache_is_made_0700_where_its_variable_points(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_DIR_VARIABLE, str(tmp_path / "cache"))
    folder = private_cache("kernel")
    assert folder == tmp_path / "cache" / "kernel"
    for path in (folder, folder.parent):
        assert stat.S_IMODE(path.stat().st_mode) & 0o077 == 0 and path.stat().st_uid == os.geteuid()


def _link(path: Path) -> None:
    (path.parent / "mine").mkdir(mode=0o700)
    path.symlink_to(path.parent / "mine")


@pytest.mark.parametrize("plant, why", [
    (_link, "a link"),
    (lambda path: path.write_text(""), "not a folder"),
    (lambda path: (path.mkdir(), path.chmod(0o777)), "mode 0777: others can write it"),
    (lambda path: (path.mkdir(mode=0o700), owned_by_another(path)), rf"owned by uid {NOBODY}, not by you \(uid 0\)"),
], ids=["link", "file", "writable-by-others", "another-users"])
def test_a_planted_cache_folder_is_refused_in_one_line(tmp_path, monkeypatch, plant, why):
    path = tmp_path / "cache"
    plant(path)
    monkeypatch.setenv(CACHE_DIR_VARIABLE, str(path))
    with pytest.raises(NotPrivate, match=rf"^cache folder {re.escape(str(path))}: {why}; refusing to load from it"):
        private_cache()


def test_a_kernel_file_of_another_user_in_the_cache_is_refused(tmp_path):
    path = tmp_path / "obbcpg_kernel-x.so"
    path.write_bytes(b"")
    owned_by_another(path)
    with pytest.raises(NotPrivate, match=rf"cache file {re.escape(str(path))}: owned by uid {NOBODY}"):
        check_private(path, folder=False)


# -- the C kernel ------------------------------------------------------------------------------
PLANTED = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) { FILE *f = fopen("PLANTED_RAN", "w"); if (f) fclose(f); }
int obb_steps(void *plan) { return 0; }
"""


def _planted_kernel(folder: Path) -> Path:
    """A kernel library under the name library() looks for, that leaves PLANTED_RAN in the working folder."""
    from obbcpg.fmi.native.build import compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    digest = hashlib.sha256(kernel.SOURCE.read_bytes() + repr(kernel.FLAGS).encode()).hexdigest()[:16]
    target = folder / f"obbcpg_kernel-{digest}.so"
    target.parent.mkdir(parents=True, exist_ok=True)
    source = folder / "planted.c"
    source.write_text(PLANTED)
    subprocess.run([compiler(), "-shared", "-fPIC", str(source), "-o", str(target)], check=True)
    return target


LOAD_KERNEL = ["-c", "from obbcpg.cosim import kernel; assert kernel.library() is not None"]


def test_a_kernel_planted_in_the_working_folders_build_is_not_loaded(tmp_path):
    shared = tmp_path / "shared"
    planted = _planted_kernel(shared / "build" / "kernel")
    owned_by_another(planted, needed=False)
    code, err = run(LOAD_KERNEL, shared, **{BUILD_DIR_VARIABLE: None, CACHE_DIR_VARIABLE: str(tmp_path / "cache")})
    assert code == 0, err
    assert not (shared / "PLANTED_RAN").exists()
    assert [p.name for p in (tmp_path / "cache" / "kernel").iterdir()] == [planted.name]  # compiled in the cache


def test_a_kernel_of_another_user_in_the_private_cache_is_refused_in_one_line(native_build, tmp_path):
    cache = tmp_path / "cache"
    planted = _planted_kernel(cache / "kernel")
    owned_by_another(planted)
    code, err = run(["-m", "obbcpg.cli", "run", SCENARIOS / "paper_fig3.toml", "--fmus", "native-fmi2",
                     "--out", tmp_path / "out"], tmp_path, **{CACHE_DIR_VARIABLE: str(cache)})
    assert code == 1
    assert re.fullmatch(rf"obbcpg run: cache file {re.escape(str(planted))}: owned by uid {NOBODY}, .*", one_line(err))
    assert not (tmp_path / "PLANTED_RAN").exists() and not (tmp_path / "out").exists()


# -- the sweep's FMUs --------------------------------------------------------------------------
def _plant_file(tmp: Path, digest: str) -> None:
    (tmp / "obbcpg-fmus").write_text("not a folder")


def _plant_fmu(tmp: Path, digest: str) -> None:
    """Another user's "FMU" under the name the sweep looks for, and links where it wrote its bytes."""
    folder = tmp / "obbcpg-fmus"
    folder.mkdir(mode=0o777)
    (folder / f"{digest}.fmu").write_bytes(b"PK planted")
    victim = tmp / "victim.txt"
    victim.write_text("mine")
    for pid in range(os.getpid(), os.getpid() + 400):  # the worker's pid is a little above ours
        (folder / f".{digest}.{pid}.part").symlink_to(victim)
    for path in folder.iterdir():
        owned_by_another(path, needed=False)


@pytest.mark.parametrize("plant", [_plant_file, _plant_fmu], ids=["plain-file", "planted-fmu-and-links"])
def test_a_sweep_ignores_what_others_put_in_the_temporary_folder_and_leaves_no_cache(fmus, tmp_path, plant):
    (tmp_path / "cpg.toml").write_text(CPG)
    (tmp_path / "two.toml").write_text(SWEEP)
    tmp, cache = tmp_path / "tmp", tmp_path / "cache"
    tmp.mkdir(mode=0o1777)
    plant(tmp, hashlib.sha256((BUILT / "HexapodCpg.fmu").read_bytes()).hexdigest())
    before = {p.name: (p.lstat().st_mode, p.read_bytes() if p.is_file() else None) for p in tmp.rglob("*")}
    code, err = run(["-m", "obbcpg.cli", "sweep", tmp_path / "two.toml", "--workers", "1", "--out",
                     tmp_path / "two.csv"], tmp_path, TMPDIR=str(tmp), **{CACHE_DIR_VARIABLE: str(cache)})
    assert code == 0, err
    assert "0 failed" in err or "failed" not in err, err
    after = {p.name: (p.lstat().st_mode, p.read_bytes() if p.is_file() else None) for p in tmp.rglob("*")}
    assert after == before  # nothing written through the links, nothing added
    assert list((cache / "fmus").iterdir()) == []  # the worker's copies removed at the end


# -- archives ----------------------------------------------------------------------------------
def _copy(fmu: Path, out: Path, extra=(), compress=zipfile.ZIP_DEFLATED) -> Path:
    """A copy of `fmu` with its members compressed by `compress`, plus the (name, bytes) `extra`."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(out, "w", compress) as target:
        for item in source.infolist():
            target.writestr(item.filename, source.read(item))
        for name, data in extra:
            target.writestr(name, data)
    return out


def _damage(fmu: Path, member: str, offset: int, byte: int) -> Path:
    """`fmu` with byte `offset` of the stored data of `member` replaced by `byte`."""
    with zipfile.ZipFile(fmu) as archive:
        info = archive.getinfo(member)
    data = bytearray(fmu.read_bytes())
    name_length, extra_length = int.from_bytes(data[info.header_offset + 26: info.header_offset + 28], "little"), \
        int.from_bytes(data[info.header_offset + 28: info.header_offset + 30], "little")
    data[info.header_offset + 30 + name_length + extra_length + offset] = byte
    fmu.write_bytes(bytes(data))
    return fmu


def _fig3(folder: Path, fmu: Path) -> Path:
    path = folder / "damaged.toml"
    path.write_text(FIG3.replace('"ObbCpg"', f'"{fmu}"'))
    return path


BINARY = "binaries/linux64/ObbCpg.so"


@pytest.mark.parametrize("what, make, message", [
    ("crc-mismatch", lambda fmu, out: _damage(_copy(fmu, out, compress=zipfile.ZIP_STORED), BINARY, 5000, 0x55),
     rf"the FMU is damaged \({BINARY}: Bad CRC-32 for file '{BINARY}'\)"),
    ("bad-deflate-stream", lambda fmu, out: _damage(_copy(fmu, out), BINARY, 0, 0xFF),
     rf"the FMU is damaged \({BINARY}: Error -3 while decompressing data: invalid block type\)"),
])
def test_a_damaged_binary_member_is_one_line_exit_1(fmus, tmp_path, what, make, message):
    path = _fig3(tmp_path, make(fmus["ObbCpg"], tmp_path / "Damaged.fmu"))
    code, err = run(["-m", "obbcpg.cli", "run", path, "--out", tmp_path / "out"], tmp_path)
    assert code == 1
    assert re.fullmatch(rf"obbcpg run: {re.escape(str(path))}: instances.obb.fmu = '.*Damaged.fmu': {message}",
                        one_line(err))
    assert not (tmp_path / "out").exists()


def test_a_library_without_the_fmi_functions_is_one_line_exit_1(fmus, tmp_path):
    from obbcpg.fmi.native.build import compiler

    if compiler() is None:
        pytest.skip("no C compiler")
    (tmp_path / "f.c").write_text("int f(void) { return 1; }\n")
    subprocess.run([compiler(), "-shared", "-fPIC", str(tmp_path / "f.c"), "-o", str(tmp_path / "f.so")], check=True)
    with zipfile.ZipFile(fmus["ObbCpg"]) as source, zipfile.ZipFile(tmp_path / "NoFmi.fmu", "w") as target:
        for item in source.infolist():
            target.writestr(item, (tmp_path / "f.so").read_bytes() if item.filename == BINARY else source.read(item))
    path = _fig3(tmp_path, tmp_path / "NoFmi.fmu")
    code, err = run(["-m", "obbcpg.cli", "run", path, "--out", tmp_path / "out"], tmp_path)
    assert code == 1
    assert re.fullmatch(rf"obbcpg run: instances.obb.fmu = '.*NoFmi.fmu': {BINARY} is no FMI 2 binary "
                        rf"\(no function fmi2\w+\)", one_line(err))


def _zeros(size: int):
    """(name, bytes) of a member of `size` zero bytes (deflated to about size / 1000)."""
    return ("resources/zeros.bin", bytes(size))


@pytest.mark.parametrize("extra, numbers", [
    ([_zeros(2**30 + 2**20)], r"\d+ members extracting to 1,07\d,\d{3},\d{3} bytes"),
    ([(f"resources/{n}", b"") for n in range(10_000)], r"10,0\d\d members extracting to [\d,]+ bytes"),
], ids=["1-GiB-inflated", "10000-members"])
def test_an_fmu_past_the_extraction_bounds_is_refused_before_anything_is_extracted(fmus, tmp_path, extra, numbers):
    bomb = _copy(fmus["ObbCpg"], tmp_path / "Bomb.fmu", extra)
    assert bomb.stat().st_size < 3 * 2**20
    path = _fig3(tmp_path, bomb)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    code, err = run(["-m", "obbcpg.cli", "run", path, "--out", tmp_path / "out"], tmp_path, TMPDIR=str(tmp))
    assert code == 2
    assert re.fullmatch(rf"obbcpg run: {re.escape(str(path))}: instances.obb.fmu = '.*Bomb.fmu': {numbers}; an FMU "
                        rf"may have at most 10,000 members and 1,073,741,824 bytes \(1 GiB\)", one_line(err))
    assert os.listdir(tmp) == []


def test_a_sweep_of_a_damaged_fmu_is_no_dask_traceback(fmus, tmp_path):
    damaged = _damage(_copy(BUILT / "HexapodCpg.fmu", tmp_path / "Damaged.fmu", compress=zipfile.ZIP_STORED),
                      "binaries/linux64/HexapodCpg.so", 5000, 0x55)
    (tmp_path / "cpg.toml").write_text(CPG.replace(str(BUILT / "HexapodCpg.fmu"), str(damaged)))
    (tmp_path / "two.toml").write_text(SWEEP)
    code, err = run(["-m", "obbcpg.cli", "sweep", tmp_path / "two.toml", "--workers", "1", "--out",
                     tmp_path / "two.csv"], tmp_path)
    assert code == 1
    assert "2 of 2 runs failed" in err and "Bad CRC-32" in (tmp_path / "two.csv").read_text()


# -- files -------------------------------------------------------------------------------------
def test_an_fmu_path_the_system_refuses_is_bad_input(fmus, tmp_path, capsys):
    from obbcpg import cli

    path = _fig3(tmp_path, Path("x" * 5000 + ".fmu"))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert one_line(capsys.readouterr().err) == (f"obbcpg run: {path}: instances.obb.fmu: cannot use the path "
                                                 f"(5004 characters): File name too long")


@pytest.mark.parametrize("name", ["...toml", "..toml"])
def test_a_scenario_named_only_by_dots_is_refused_and_writes_nothing(fmus, tmp_path, monkeypatch, capsys, name):
    from obbcpg import cli

    monkeypatch.chdir(tmp_path)
    Path(name).write_text(FIG3)
    assert cli.main(["run", name]) == 2
    assert one_line(capsys.readouterr().err) == (
        f"obbcpg run: {name}: a scenario's name (its file name without .toml) must have a character other than '.' "
        f"(its results would be written to results/{Path(name).stem})")
    assert sorted(os.listdir(tmp_path)) == [name]


# -- MuJoCo's log file ---------------------------------------------------------------------------
def test_mujocos_warnings_are_python_warnings_and_no_log_file_is_written(tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    from obbcpg.core.legs import COMMANDS
    from obbcpg.core.mujoco_body import MujocoBody
    from obbcpg.paths import MODELS

    monkeypatch.chdir(tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    (tmp_path / "MUJOCO_LOG.TXT").symlink_to(victim)  # planted: MuJoCo's default would append through it
    body = MujocoBody(MODELS / "mujoco_hexapod.xml")
    body.data.qvel[:] = 1e300
    with pytest.warns(RuntimeWarning, match=r"^MuJoCo: Nan, Inf or huge value in QVEL at DOF 0\. The simulation is "
                                            r"unstable\."):
        try:
            body.step(0.0, 0.01, dict.fromkeys(COMMANDS, 0.5))
        except (ValueError, ArithmeticError):
            pass
    assert victim.read_text() == "mine" and sorted(os.listdir(tmp_path)) == ["MUJOCO_LOG.TXT", "victim.txt"]


WARN_AFTER_UNLOAD = """
import sys, warnings
import fmpy
from obbcpg.core.legs import COMMANDS
from obbcpg.core.mujoco_body import MujocoBody
from obbcpg.paths import MODELS

fmpy.simulate_fmu(sys.argv[1], stop_time=0.02, output_interval=0.01)  # loads, frees and unloads the binary
body = MujocoBody(MODELS / "mujoco_hexapod.xml")
body.data.qvel[:] = 1e300
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    try:
        body.step(0.0, 0.01, dict.fromkeys(COMMANDS, 0.5))
    except (ValueError, ArithmeticError):
        pass
print(sum(str(w.message).startswith("MuJoCo: ") for w in caught))
"""


@pytest.mark.parametrize("version", [2, 3])
def test_a_native_mujoco_fmu_gives_back_the_warning_handler_when_unloaded(native, tmp_path, version):
    """MuJoCo's warning handler is one for the process: the native FMU's, pointing into its binary,
    must be gone when the binary is unloaded, or the host's next MuJoCo warning calls into nothing."""
    if ("MujocoHexapod", version) not in native:
        pytest.skip("MujocoHexapod was not built (no mujoco engine)")
    done = subprocess.run([sys.executable, "-c", WARN_AFTER_UNLOAD, str(native["MujocoHexapod", version].path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr  # a dangling handler: -11 (SIGSEGV)
    assert int(done.stdout.split()[-1]) >= 1  # the warning reached Python's handler again
    assert os.listdir(tmp_path) == []  # and no MUJOCO_LOG.TXT
