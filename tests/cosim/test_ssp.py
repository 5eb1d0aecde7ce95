"""SSP export: the .ssd is valid SSP 1.0 (fmpy's copy of the schema), made with an XML
library, and the schedule reaches the FMUs through the SignalTable component; a package of
native FMUs holds no Python FMU and runs in fmpy's simulate_ssp and libcosim.
(The SignalTable itself: tests/fmi/test_signal_table.py.)"""

import io
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from obbcpg.cosim.scenario import load_scenario
from obbcpg.cli import main
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.ssp import SCHEDULE, export_ssp, simulate_exported

from conftest import SCENARIOS  # noqa: E402

SCHEMA = Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"


def ssd_of(ssp: Path) -> etree._Element:
    with zipfile.ZipFile(ssp) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd"))


@pytest.mark.parametrize("name", ["paper_fig2a", "paper_fig3", "hexapod_transitions", "quadruped_walk_trot"])
def test_every_export_validates_against_the_ssp_1_0_schema(fmus, tmp_path, name):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    ssd = ssd_of(export_ssp(load_scenario(SCENARIOS / f"{name}.toml"), tmp_path / f"{name}.ssp"))
    assert schema.validate(ssd), schema.error_log
    # No system-level connectors: every connection runs between two components.
    assert ssd.find(f"{SSD}System/{SSD}Connectors") is None
    assert all(c.get("startElement") and c.get("endElement") for c in ssd.iter(f"{SSD}Connection"))


def test_the_schema_check_can_fail(fmus, tmp_path):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    ssd = ssd_of(export_ssp(load_scenario(SCENARIOS / "paper_fig3.toml"), tmp_path / "fig3.ssp"))
    ssd.find(f"{SSD}System/{SSD}Elements/{SSD}Component").set("kind", "bogus")
    assert not schema.validate(ssd)


def test_the_schedule_is_a_component_wired_to_the_scheduled_inputs(fmus, tmp_path):
    ssp = export_ssp(load_scenario(SCENARIOS / "paper_fig3.toml"), tmp_path / "fig3.ssp")
    ssd = ssd_of(ssp)
    wires = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in ssd.iter(f"{SSD}Connection")]
    assert wires == [(SCHEDULE, "obb_dr_j", "obb", "dr_j"), (SCHEDULE, "obb_s_j", "obb", "s_j")]
    with zipfile.ZipFile(ssp) as zf:
        assert sorted(zf.namelist()) == ["SystemStructure.ssd", "resources/ObbCpg.fmu", "resources/SignalTable.fmu"]


def test_export_after_fmus_ran_in_this_process_runs_in_fmpy(fmus, tmp_path):
    """pythonfmu's builder copies the pythonfmu it was imported from; after an FMU ran here that
    is the FMU's extracted copy, so the table FMU is built in a fresh process."""
    scenario = load_scenario(SCENARIOS / "paper_fig3.toml")
    run_scenario(scenario, log=None)
    out = simulate_exported(scenario, export_ssp(scenario, tmp_path / "fig3.ssp"))
    # Row labelled t: after the step from t. The command of 40 s acts from update 14 (42 s): row 41.
    assert list(out["obb.r_j_eff"][40:43]) == [12, 3, 3]


def simulate_ssp_csv(scenario, ssp: Path, out: Path) -> Path:
    """fmpy's simulate_ssp result as a user writes it (fmpy.util.write_csv): rows as fmpy labels them."""
    from fmpy.util import write_csv

    result = simulate_exported(scenario, ssp)
    write_csv(str(out), result[: scenario.steps])  # the running-sum time adds a row past the stop
    return out


def short_transitions(folder: Path) -> Path:
    """hexapod_transitions shortened to 3 s (changes at 1 s and 2 s), with its references, in `folder`."""
    text = (SCENARIOS / "hexapod_transitions.toml").read_text()
    text = text.replace("stop = 60.0", "stop = 3.0").replace("time = 20.0", "time = 1.0").replace("time = 40.0", "time = 2.0")
    path = folder / "walk.toml"
    path.write_text(text)
    assert main(["refs", "--update", str(path)]) == 0
    return path


def test_fmpy_simulate_ssp_matches_the_jacobi_reference_without_initial_exchange(fmus, tmp_path, capsys):
    path = short_transitions(tmp_path)
    scenario = load_scenario(path)
    csv = simulate_ssp_csv(scenario, export_ssp(scenario, tmp_path / "walk.ssp"), tmp_path / "fmpy.csv")
    capsys.readouterr()
    assert main(["check", str(path), "--result", str(csv), "--rows-after-step"]) == 0
    assert capsys.readouterr().out.strip().endswith("matches the Jacobi reference without initial exchange")
    # As fmpy labels its rows, the result lacks the stop; the message says what to do.
    assert main(["check", str(path), "--result", str(csv)]) == 2
    assert "covers t = 0..2.99 s; the reference spans 0..3 s; if each row labelled t holds the values after the " \
           "step from t (fmpy's simulate_ssp), give --rows-after-step" in capsys.readouterr().err


# -- a package of native FMUs --------------------------------------------------------------
def native_package(tmp_path: Path, fmus: str = "native") -> tuple[Path, Path]:
    """(scenario file, .ssp) of hexapod_transitions exported with the native FMUs."""
    path = SCENARIOS / "hexapod_transitions.toml"
    assert main(["export-ssp", str(path), "--fmus", fmus, "--out", str(tmp_path / "native.ssp")]) == 0
    return path, tmp_path / "native.ssp"


def python_parts(ssp: Path) -> list[str]:
    """What in the package's FMUs is pythonfmu's: its slave module list, a binary linking or naming Python."""
    found = []
    with zipfile.ZipFile(ssp) as package:
        for entry in package.namelist():
            if not entry.endswith(".fmu"):
                continue
            with zipfile.ZipFile(io.BytesIO(package.read(entry))) as fmu:
                for name in fmu.namelist():
                    if name.endswith("slavemodule.txt") or name.endswith(".py"):
                        found.append(f"{entry}:{name}")
                    elif name.startswith("binaries/") and (b"pythonfmu" in fmu.read(name).lower()
                                                           or b"libpython" in fmu.read(name)):
                        found.append(f"{entry}:{name}")
    return found


def assert_conformant(fmu: Path, version: int) -> None:
    """fmpy validate and fmu-manipulation-toolbox's check find nothing."""
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu)) == []
    done = subprocess.run([str(Path(sys.executable).with_name("fmutool")), "-input", str(fmu), "-check"],
                          capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and f"No semantic error against the FMI-{version} standard" in text, text
    assert "ERROR" not in text, text


def test_a_native_package_holds_no_python_fmu(native_build, tmp_path, capsys):
    _, ssp = native_package(tmp_path)
    with zipfile.ZipFile(ssp) as package:
        assert sorted(package.namelist()) == ["SystemStructure.ssd", "resources/HexapodCpg.fmu",
                                              "resources/LegDynamics.fmu", "resources/SignalTable.fmu"]
        table = zipfile.ZipFile(io.BytesIO(package.read("resources/SignalTable.fmu")))
        assert sorted(table.namelist()) == ["binaries/linux64/SignalTable.so", "modelDescription.xml"]
        assert b'(native flavour, C)"' in table.read("modelDescription.xml")  # generationTool
        # a bare `fmpy simulate` of the table runs the scenario's experiment
        experiment = etree.fromstring(table.read("modelDescription.xml")).find("DefaultExperiment").attrib
        assert experiment == {"startTime": "0.0", "stopTime": "60.0", "stepSize": "0.01"}
    assert python_parts(ssp) == []
    # the table generated for this export passes fmpy validate and fmutool's check (FMI 3: test below)
    (tmp_path / "SignalTable.fmu").write_bytes(zipfile.ZipFile(ssp).read("resources/SignalTable.fmu"))
    assert_conformant(tmp_path / "SignalTable.fmu", 2)
    # the Python flavour's package has pythonfmu in every FMU: the check can fail
    assert main(["export-ssp", str(SCENARIOS / "hexapod_transitions.toml"), "--out", str(tmp_path / "py.ssp")]) == 0
    assert {part.partition(":")[0] for part in python_parts(tmp_path / "py.ssp")} == {
        "resources/HexapodCpg.fmu", "resources/LegDynamics.fmu", "resources/SignalTable.fmu"}
    with zipfile.ZipFile(tmp_path / "py.ssp") as package:
        table = zipfile.ZipFile(io.BytesIO(package.read("resources/SignalTable.fmu")))
        experiment = etree.fromstring(table.read("modelDescription.xml")).find("DefaultExperiment").attrib
        assert {k: float(v) for k, v in experiment.items()} == {"startTime": 0.0, "stopTime": 60.0, "stepSize": 0.01}


SSP_RUN = """
import sys
from fmpy.util import write_csv
from obbcpg.cosim.scenario import load_scenario
from obbcpg.cosim.ssp import simulate_exported
scenario = load_scenario(sys.argv[1], fmus="native")
write_csv(sys.argv[3], simulate_exported(scenario, sys.argv[2])[: scenario.steps])
"""


def test_fmpy_simulate_ssp_of_the_native_package_exits_cleanly_and_passes_check(native_build, tmp_path, capsys):
    """Ten runs, each in its own process (an abort at exit shows only in the exit status), of
    hexapod_transitions shortened to 3 s; bench/ssp_exit.py runs the whole one 100 times.
    With the Python SignalTable 7 of 55 runs of the whole one aborted."""
    path = short_transitions(tmp_path)
    ssp = export_ssp(load_scenario(path, fmus="native"), tmp_path / "native.ssp")
    codes = [subprocess.run([sys.executable, "-c", SSP_RUN, str(path), str(ssp), str(tmp_path / f"run{i}.csv")],
                            capture_output=True, text=True).returncode for i in range(10)]
    assert codes == [0] * 10
    capsys.readouterr()
    assert main(["check", str(path), "--fmus", "native", "--result", str(tmp_path / "run0.csv"),
                 "--rows-after-step"]) == 0
    assert capsys.readouterr().out.strip().endswith("matches the Jacobi reference without initial exchange")
    assert len({(tmp_path / f"run{i}.csv").read_text() for i in range(10)}) == 1


def test_libcosim_runs_the_native_package_and_passes_check(native_build, tmp_path, capsys):
    from obbcpg.cosim.libcosim import run_in_subprocess

    path, ssp = native_package(tmp_path)
    csv = run_in_subprocess(path, tmp_path / "libcosim.csv", ssp, fmus="native")
    capsys.readouterr()
    assert main(["check", str(path), "--fmus", "native", "--result", str(csv)]) == 0
    assert capsys.readouterr().out.strip().endswith("matches the Jacobi reference with initial exchange")


def test_a_native_fmi3_package_has_an_fmi3_signal_table(native_build, tmp_path):
    _, ssp = native_package(tmp_path, "native-fmi3")
    with zipfile.ZipFile(ssp) as package:
        table = zipfile.ZipFile(io.BytesIO(package.read("resources/SignalTable.fmu")))
        assert sorted(table.namelist()) == ["binaries/x86_64-linux/SignalTable.so", "modelDescription.xml"]
        assert b'fmiVersion="3.0"' in table.read("modelDescription.xml")
        (tmp_path / "SignalTable.fmu").write_bytes(package.read("resources/SignalTable.fmu"))
    assert_conformant(tmp_path / "SignalTable.fmu", 3)


def test_export_ssp_without_a_c_compiler_is_one_line_not_a_traceback(native_build, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler")
    code = main(["export-ssp", str(SCENARIOS / "hexapod_transitions.toml"), "--fmus", "native",
                 "--out", str(tmp_path / "n.ssp")])
    err = capsys.readouterr().err.strip()
    assert code == 1 and len(err.splitlines()) == 1, err
    assert err.endswith("the schedule's SignalTable.fmu: CC = 'no-such-compiler' is not on PATH: the native FMUs "
                        "are not built")
    assert not (tmp_path / "n.ssp").exists()


def test_a_scenario_with_a_signal_table_of_its_own_keeps_both(native_build, tmp_path):
    path = tmp_path / "tables.toml"
    path.write_text('[experiment]\nstart = 0.0\nstop = 2.0\nstep = 0.25\n\n[instances.table]\nfmu = "SignalTable"\n\n'
                    '[instances.obb]\nfmu = "ObbCpg"\n\n[[schedule]]\ntime = 0.5\nset = { obb.s_i = true }\n\n'
                    '[record]\nvariables = ["table.*", "obb.*"]\n')
    ssp = export_ssp(load_scenario(path, fmus="native"), tmp_path / "tables.ssp")
    with zipfile.ZipFile(ssp) as package:
        assert sorted(package.namelist()) == ["SystemStructure.ssd", "resources/ObbCpg.fmu", "resources/SignalTable.fmu",
                                              "resources/schedule_SignalTable.fmu"]
    sources = {c.get("name"): c.get("source") for c in ssd_of(ssp).iter(f"{SSD}Component")}
    assert sources == {"table": "resources/SignalTable.fmu", "obb": "resources/ObbCpg.fmu",
                       SCHEDULE: "resources/schedule_SignalTable.fmu"}


def test_export_ssp_says_how_to_run_the_package_and_obbcpg_run_ssp_runs_it(fmus, tmp_path, capsys, monkeypatch):
    """fmpy's simulate_ssp reads no stop time from the package (a bare call runs 0..1 s): the
    command prints the call that gives it, obbcpg.run_ssp, and the check of what it records."""
    import obbcpg

    monkeypatch.chdir(tmp_path)
    (tmp_path / "scenarios").mkdir()
    for path in SCENARIOS.glob("paper_fig3*"):
        (tmp_path / "scenarios" / path.name).write_bytes(path.read_bytes())
    assert main(["export-ssp", "scenarios/paper_fig3.toml", "--out", "fig3.ssp"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "SSP package: fig3.ssp (0..120 s, step 1 s)"
    assert "stop_time=120, step_size=1" in lines[1]
    python, check = lines[2].strip(), lines[3].strip()
    assert python.startswith("python -c ") and check.startswith("obbcpg check ")
    assert lines[5].strip() == "python -m obbcpg.cosim.libcosim scenarios/paper_fig3.toml libcosim.csv --ssp fig3.ssp"
    done = subprocess.run([sys.executable, "-c", python[len('python -c "'):-1]], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert main(check.split()[1:]) == 0, capsys.readouterr().out
    rows = obbcpg.run_ssp("scenarios/paper_fig3.toml", "fig3.ssp")
    assert len(rows) == 120 and rows["time"][-1] == 119.0 and list(rows["obb.r_j_eff"][40:43]) == [12, 3, 3]
    with pytest.raises(ValueError, match="nope.ssp: no such SSP package; write it with `obbcpg export-ssp"):
        obbcpg.run_ssp("scenarios/paper_fig3.toml", "nope.ssp")
