"""Per-FMU Cross-Check sets (scenarios/fmus/): regenerated as committed, the leg model alone
with recorded commands reproduces the coupled run, our runner and fmpy's command line pass."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from obbcpg import cli
from obbcpg.conformance.fmusets import CASES, write_fmu_sets

from conftest import BUILT, COMMITTED_SCENARIOS, SCENARIOS  # noqa: E402

FMPY = Path(sys.executable).parent / "fmpy"
SETS = SCENARIOS / "fmus"


def read(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.array([line.split(",") for line in lines[1:]], dtype=float)


def without_fmu_line(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if not line.startswith("fmu = "))


def test_committed_sets_equal_what_refs_regenerates(fmus, tmp_path):
    write_fmu_sets(SCENARIOS, tmp_path)
    fresh = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.*"))
    committed = sorted(str(p.relative_to(COMMITTED_SCENARIOS / "fmus")) for p in (COMMITTED_SCENARIOS / "fmus").rglob("*.*"))
    assert fresh == committed and len(fresh) == 5 * len(CASES) - 1  # the SignalTable has no inputs
    for name in fresh:
        ours, theirs = tmp_path / name, COMMITTED_SCENARIOS / "fmus" / name
        if name.endswith("_ref.csv"):  # the same arithmetic; allow the last bit of another machine's libm
            (header, new), (old_header, old) = read(ours), read(theirs)
            assert header == old_header and new.shape == old.shape, name
            assert np.allclose(new, old, rtol=0, atol=1e-12 * np.ptp(old, axis=0).max() + 1e-15), name
        else:
            assert without_fmu_line(ours.read_text()) == without_fmu_line(theirs.read_text()), name


def test_the_legs_alone_with_recorded_commands_reproduce_the_coupled_run():
    for case, scenario in (("LegDynamics_wave", "hexapod_wave"), ("LegDynamics_transitions", "hexapod_transitions")):
        names, alone = read(SETS / case / "LegDynamics_ref.csv")
        coupled_names, coupled = read(SCENARIOS / f"{scenario}_ref.csv")
        assert np.array_equal(alone[:, 0], coupled[:, 0])
        for c, name in enumerate(names[1:], start=1):
            assert np.array_equal(alone[:, c], coupled[:, coupled_names.index(name)]), (case, name)


def test_our_runner_passes_every_set(fmus, capsys):
    assert cli.main(["check", *map(str, sorted(SETS.glob("*/*.toml")))]) == 0, capsys.readouterr().out
    assert f"{len(CASES)} of {len(CASES)} scenarios pass" in capsys.readouterr().out


def fmpy_legs(tmp_path: Path, *inputs: str) -> Path:
    out = tmp_path / "legs.csv"
    done = subprocess.run([str(FMPY), "simulate", str(BUILT / "LegDynamics.fmu"), *inputs, "--output-interval", "0.01",
                           "--stop-time", "20", "--output-file", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return out


def test_fmpy_simulate_with_the_input_file_passes_the_legs_set(fmus, tmp_path, capsys):
    case = SETS / "LegDynamics_wave"
    result = fmpy_legs(tmp_path, "--input-file", str(case / "LegDynamics_in.csv"))
    assert cli.main(["check", str(case / "LegDynamics.toml"), "--result", str(result), "--instance", "legs"]) == 0, \
        capsys.readouterr().out
    # Without the recorded commands the legs stand still: it fails, naming a leg signal.
    capsys.readouterr()
    result = fmpy_legs(tmp_path)
    assert cli.main(["check", str(case / "LegDynamics.toml"), "--result", str(result), "--instance", "legs"]) == 1
    assert "first failing signal legs." in capsys.readouterr().out
