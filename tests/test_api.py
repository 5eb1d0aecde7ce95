"""The Python API at the top of the package (docs/api.md): obbcpg.run, obbcpg.check,
obbcpg.load_scenario, the Result they return; `import obbcpg` imports none of it."""

import subprocess
import sys
import tomllib

import numpy as np
import pytest

import obbcpg

from conftest import BUILT, SCENARIOS

FIG3 = SCENARIOS / "paper_fig3.toml"


@pytest.fixture(scope="module")
def fig3(fmus):
    return obbcpg.run(FIG3, log=None)


def test_import_obbcpg_imports_no_numpy_fmpy_nor_matplotlib_until_an_api_name_is_used():
    code = ("import sys, obbcpg; heavy = ('numpy', 'fmpy', 'matplotlib', 'distributed');"
            "print(sorted(m for m in heavy if m in sys.modules)); obbcpg.run;"
            "print(sorted(m for m in heavy if m in sys.modules)); print(sorted(obbcpg.__all__))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "[]", "['numpy']",
        "['CheckReport', 'CoSimulationError', 'Result', 'Scenario', '__version__', 'check', 'load_scenario', 'run', "
        "'run_ssp']"]
    with pytest.raises(AttributeError, match="module 'obbcpg' has no attribute 'runn'"):
        obbcpg.runn


def test_run_returns_the_result_times_columns_and_array(fig3):
    r = fig3
    assert isinstance(r, obbcpg.Result) and r.complete and r.algorithm == "gauss-seidel"
    assert repr(r) == "<Result of paper_fig3: 121 rows x 12 columns, 0..120 s, complete>"
    assert np.array_equal(r.times(), np.arange(121.0))
    assert r.array().shape == (121, len(r.names)) and r.names[:2] == ("obb.dr_j", "obb.s_j")
    # the command at 40 s is in force from update 14 (t = 42 s): r_j 12 -> 3
    r_j = r.column("obb.r_j_eff")
    assert set(r_j[r.times() < 42]) == {12} and set(r_j[r.times() >= 42]) == {3}
    assert np.array_equal(r.array()[:, r.names.index("obb.v_i")], r.column("obb.v_i"))
    with pytest.raises(ValueError, match=r"'obb.nothing' was not recorded \(recorded: obb.dr_j, obb.s_j, "):
        r.column("obb.nothing")


def test_to_pandas_types_each_column_and_indexes_by_time(fig3):
    frame = fig3.to_pandas()
    assert frame.index.name == "time" and list(frame.index) == list(range(121))
    assert list(frame.columns) == list(fig3.names)
    assert {str(frame[n].dtype) for n in ("obb.r_j_eff", "obb.dr_j")} == {"int64"}
    assert str(frame["obb.s_j"].dtype) == "bool" and str(frame["obb.M_i"].dtype) == "float64"
    assert frame.loc[42.0, "obb.r_j_eff"] == 3 and frame.loc[41.0, "obb.r_j_eff"] == 12


def test_to_pandas_without_pandas_is_one_line_naming_the_pip_command(fmus):
    code = (f"import sys; sys.modules['pandas'] = None; import obbcpg\n"
            f"r = obbcpg.run({str(FIG3)!r}, log=None)\n"
            "try:\n    r.to_pandas()\nexcept ImportError as e:\n    print(e)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout == "Result.to_pandas needs pandas, which obbcpg does not install: pip install pandas\n"


def test_a_scenario_from_a_dict_runs_as_the_file_does(fig3, tmp_path, monkeypatch):
    with open(FIG3, "rb") as stream:
        table = tomllib.load(stream)
    from_dict = obbcpg.run(table, base=SCENARIOS, name="fig3_dict", log=None)
    assert np.array_equal(from_dict.array(), fig3.array()) and from_dict.names == fig3.names
    assert from_dict.scenario.name == "fig3_dict" and from_dict.scenario.path == SCENARIOS / "fig3_dict.toml"
    # relative FMU paths of a dict: relative to the current directory when no base is given
    monkeypatch.chdir(BUILT)
    table["instances"]["obb"]["fmu"] = "ObbCpg.fmu"
    assert obbcpg.load_scenario(table).instances["obb"].fmu == BUILT / "ObbCpg.fmu"


def test_a_bad_dict_is_one_line_naming_the_dict_and_the_entry(fmus):
    with open(FIG3, "rb") as stream:
        table = tomllib.load(stream)
    table["experiment"]["step"] = 0
    with pytest.raises(ValueError) as error:
        obbcpg.load_scenario(table, base=SCENARIOS, name="mine")
    assert str(error.value) == "scenario 'mine' (a dict): experiment.step = 0: the communication step must be > 0 s"
    for bad, message in ((dict(table, name="x"), "scenario 'scenario' (a dict): name: unknown entry"),
                         ([table], "scenario = [{"), ("missing.toml", "missing.toml: no such scenario file")):
        with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
            obbcpg.load_scenario(bad)
    with pytest.raises(ValueError, match=r"name = 'a b': a scenario's name must be letters, digits, '_' or '-'"):
        obbcpg.load_scenario(table, name="a b")


def test_check_a_result_of_run_a_csv_or_a_run_made_now(fig3, tmp_path):
    report = obbcpg.check(FIG3, result=fig3)
    assert isinstance(report, obbcpg.CheckReport) and report.passed
    assert report.text().splitlines()[-1] == ("paper_fig3: PASS (10 of 10 signals pass): matches the reference (no "
                                              "connections: every coupling semantics gives the same traces)")
    assert obbcpg.check(FIG3, result=fig3.write_csv(tmp_path / "fig3.csv")).passed
    assert obbcpg.check(str(FIG3)).passed
    broken = obbcpg.run(FIG3, log=None)
    broken.array()[60:, broken.names.index("obb.v_i")] = 1 - broken.array()[60:, broken.names.index("obb.v_i")]
    failed = obbcpg.check(FIG3, result=broken)
    assert not failed.passed and failed.closest.first_failure().signal == "obb.v_i"


def test_check_refuses_what_it_cannot_compare_in_one_line(fig3):
    with open(FIG3, "rb") as stream:
        from_dict = obbcpg.load_scenario(tomllib.load(stream), base=SCENARIOS, name="fig3_dict")
    cases = ((lambda: obbcpg.check(from_dict), f"{SCENARIOS / 'fig3_dict.toml'}: a scenario made from a dict has no "
              "reference traces: write it to a file, then `obbcpg refs --update FILE`"),
             (lambda: obbcpg.check(FIG3, result=fig3, fmus="native"), "fmus = 'native': the result is already run; "
              "give fmus only to run the FMUs now"),
             (lambda: obbcpg.check(tomllib.loads(FIG3.read_text()), result=fig3), "scenario = a dict: a scenario "
              "made from a dict has no reference traces: write it to a file, then `obbcpg refs --update FILE`"),
             (lambda: obbcpg.check(42), "scenario = 42: give a scenario file or a Scenario loaded from one"),
             (lambda: obbcpg.check(FIG3, result=42), "result = 42: give a Result of obbcpg.run, a CSV file, or None"),
             (lambda: obbcpg.check(FIG3, instance="obb"), "rename, instance and rows_after_step describe a CSV "
              "result; give result=FILE"))
    for call, message in cases:
        with pytest.raises(ValueError) as error:
            call()
        assert str(error.value) == message


def test_warnings_of_a_scenario_name_the_line_that_called_the_api(fmus):
    """Inputs nothing drives: the warning points at the user's call, not into obbcpg."""
    walk = {"experiment": {"stop": 0.2, "step": 0.1}, "instances": {"obb": {"fmu": "ObbCpg"}},
            "record": {"variables": ["obb.v_i"]}}
    for call in (lambda: obbcpg.load_scenario(walk), lambda: obbcpg.run(walk, log=None)):
        with pytest.warns(UserWarning, match="is not connected nor scheduled") as caught:
            call()
        assert len(caught) == 4 and {w.filename for w in caught} == {__file__}, [(w.filename, w.lineno) for w in caught]
