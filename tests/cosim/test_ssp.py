"""SSP export: the .ssd is valid SSP 1.0 (fmpy's copy of the schema), made with an XML
library, and the schedule reaches the FMUs through the SignalTable component."""

import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy import simulate_fmu
from lxml import etree

from obbcpg.cosim.scenario import load_scenario
from obbcpg.cli import main
from obbcpg.cosim.master import run_scenario
from obbcpg.cosim.ssp import SCHEDULE, export_ssp, simulate_exported
from obbcpg.fmi.signal_table import build_signal_table

from conftest import BUILT, SCENARIOS  # noqa: E402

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


def test_signal_table_outputs_each_value_from_its_time_on(tmp_path):
    fmu = build_signal_table([("x", "Real"), ("n", "Integer"), ("b", "Boolean")], [0.0, 2.0, 3.0],
                             [[0.5, 0, False], [1.5, -9, True], [2.5, 4, True]], tmp_path / "SignalTable.fmu")
    out = simulate_fmu(str(fmu), stop_time=4.0, output_interval=1.0, output=["x", "n", "b"])
    assert list(out["time"]) == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert list(out["x"]) == [0.5, 0.5, 1.5, 2.5, 2.5]
    assert list(out["n"]) == [0, 0, -9, 4, 4]
    assert list(out["b"]) == [False, False, True, True, True]


def test_signal_table_refuses_a_name_that_is_no_identifier(tmp_path):
    with pytest.raises(ValueError, match="output 'obb.dr_j' of type 'Integer'"):
        build_signal_table([("obb.dr_j", "Integer")], [0.0], [[1]], tmp_path / "SignalTable.fmu")


def simulate_ssp_csv(scenario, ssp: Path, out: Path) -> Path:
    """fmpy's simulate_ssp result as a user writes it (fmpy.util.write_csv): rows as fmpy labels them."""
    from fmpy.util import write_csv

    result = simulate_exported(scenario, ssp)
    write_csv(str(out), result[: scenario.steps])  # the running-sum time adds a row past the stop
    return out


def test_fmpy_simulate_ssp_matches_the_jacobi_reference_without_initial_exchange(fmus, tmp_path, capsys):
    text = (SCENARIOS / "hexapod_transitions.toml").read_text()
    text = text.replace("stop = 60.0", "stop = 3.0").replace("time = 20.0", "time = 1.0").replace("time = 40.0", "time = 2.0")
    path = tmp_path / "walk.toml"
    path.write_text(text)
    assert main(["refs", "--update", str(path)]) == 0
    scenario = load_scenario(path)
    csv = simulate_ssp_csv(scenario, export_ssp(scenario, tmp_path / "walk.ssp"), tmp_path / "fmpy.csv")
    capsys.readouterr()
    assert main(["check", str(path), "--result", str(csv), "--rows-after-step"]) == 0
    assert capsys.readouterr().out.strip().endswith("matches the Jacobi reference without initial exchange")
    # As fmpy labels its rows, the result lacks the stop; the message says what to do.
    assert main(["check", str(path), "--result", str(csv)]) == 2
    assert "covers t = 0..2.99 s; the reference spans 0..3 s; if each row labelled t holds the values after the " \
           "step from t (fmpy's simulate_ssp), give --rows-after-step" in capsys.readouterr().err
