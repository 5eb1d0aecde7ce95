"""Scenario files: every bad input is one line naming file, entry and value, before any FMU loads."""

import os
import warnings
from pathlib import Path

import pytest

from obbcpg.cli import main
from obbcpg.cosim.scenario import load_scenario

from conftest import BUILT  # noqa: E402

GOOD = """
description = "hexapod CPG alone, one transition"
connections = []
[experiment]
start = 0.0
stop = 2.0
step = 0.01
algorithm = "jacobi"
[instances.cpg]
fmu = "{build}/HexapodCpg.fmu"
parameters = {{ gait = "wave", update_period = 0.1, dr_extensor = 0, s_extensor = false }}
[instances.obb]
fmu = "{build}/ObbCpg.fmu"
parameters = {{ dr_i = 0, dr_j = 0, s_i = false, s_j = false }}
[[schedule]]
time = 1.0
label = "3/1"
set = {{ cpg.s_flexor = true, cpg.dr_flexor = -2 }}
[record]
variables = ["cpg.flexor_*", "cpg.r_*_eff", "cpg.s_flexor", "obb.v_i"]
interval = 0.1
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scenario.toml"
    path.write_text(text.format(build=BUILT))
    return path


def test_a_good_scenario_loads(fmus, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = load_scenario(write(tmp_path, GOOD))
    assert s.steps == 200 and s.record_every == 10 and s.rows == 21
    assert [v.path for v in s.record] == [f"cpg.flexor_{leg}" for leg in ("L1", "L2", "L3", "R1", "R2", "R3")] + \
        ["cpg.r_flexor_eff", "cpg.r_extensor_eff", "cpg.s_flexor", "obb.v_i"]
    assert s.schedule[0].point == 100 and s.time(100) == 1.0
    assert s.time(7) == 7 * 0.01  # start + n * step, no running sum


def test_connections_in_graph_order_and_the_compact_form(fmus, tmp_path):
    assert "LegDynamics" in fmus
    text = GOOD.replace('connections = []', 'connections = ["cpg.flexor_* -> legs.flexor_*", '
                                                '"cpg.extensor_L1 -> legs.extensor_L1"]')
    text = text.replace("[instances.obb]", '[instances.legs]\nfmu = "{build}/LegDynamics.fmu"\n[instances.obb]')
    text = text.replace("[instances.cpg]", "[instances.zz]\nfmu = \"{build}/ObbCpg.fmu\"\n"
                                           "parameters = {{ dr_i = 0, dr_j = 0, s_i = false, s_j = false }}\n[instances.cpg]")
    with pytest.warns(UserWarning) as warned:
        s = load_scenario(write(tmp_path, text))
    unconnected = {str(w.message).split(": input ")[1].split(" ")[0] for w in warned}
    assert unconnected == {f"legs.extensor_{leg}" for leg in ("L2", "L3", "R1", "R2", "R3")}
    assert len(s.connections) == 7
    assert [(c.source.path, c.target.path) for c in s.connections][:2] == [
        ("cpg.flexor_L1", "legs.flexor_L1"), ("cpg.flexor_L2", "legs.flexor_L2")]
    assert s.order.index("cpg") < s.order.index("legs")


BAD = {
    "malformed TOML": (("stop = 2.0\n", "stop = 2.0 s\n"),
                       r"scenario.toml: not valid TOML: .*line 6"),
    "unknown instance in a connection": (("connections = []", 'connections = ["cpu.flexor_L1 -> obb.dr_i"]'),
                                         r"connections\[0\] 'cpu.flexor_L1 -> obb.dr_i': unknown instance 'cpu' "
                                         r"\(did you mean 'cpg'\?\)"),
    "unknown variable": (("connections = []", 'connections = ["cpg.flexor_L7 -> obb.dr_i"]'),
                         r"HexapodCpg \(cpg\) has no variable 'flexor_L7' \(did you mean 'flexor_L\d'\?\)"),
    "two outputs": (("connections = []", 'connections = ["cpg.flexor_L1 -> obb.v_i"]'),
                    r"obb.v_i is an output; a connection between two outputs"),
    "mismatched types": (("connections = []", 'connections = ["cpg.r_flexor_eff -> obb.v_i"]'),
                         r"obb.v_i is an output"),
    "mismatched types to an input": (("connections = []", 'connections = ["cpg.flexor_L1 -> obb.dr_i"]'),
                                     r"mismatched types, cpg.flexor_L1 is Real and obb.dr_i is Integer"),
    "connection from an input": (("connections = []", 'connections = ["cpg.dr_flexor -> obb.dr_i"]'),
                                 r"cpg.dr_flexor is an input; a connection starts at an output"),
    "input driven twice": (("connections = []", 'connections = ["obb.r_i_eff -> cpg.dr_flexor"]'),
                           r"cpg.dr_flexor is driven by connections\[0\]"),
    "schedule of a parameter": (("cpg.dr_flexor = -2", "cpg.update_period = 0.2"),
                                r"schedule\[0\].set.cpg.update_period = 0.2: cpg.update_period is a parameter; only "
                                r"inputs can change during a run; set it once in \[instances.NAME.parameters\]"),
    "schedule after the stop": (("time = 1.0", "time = 2.5"),
                                r"schedule\[0\].time = 2.5: outside the time span \(0.0 s, 2.0 s\)"),
    "schedule at the start": (("time = 1.0", "time = 0.0"), r"schedule\[0\].time = 0.0: outside the time span"),
    "schedule off the grid": (("time = 1.0", "time = 1.005"), r"schedule\[0\].time = 1.005: not a communication point"),
    "schedule value of the wrong type": (("cpg.s_flexor = true", "cpg.s_flexor = 1"),
                                         r"schedule\[0\].set.cpg.s_flexor = 1: cpg.s_flexor is Boolean, give true or false"),
    "missing FMU": (("ObbCpg.fmu", "NoSuch.fmu"),
                    r"instances.obb.fmu = '.*NoSuch.fmu': no such file \(.*NoSuch.fmu\); FMUs there: .*ObbCpg.fmu"),
    "unknown flavour": (("connections = []", 'connections = []\nfmus = "rust"'),
                        r"fmus = 'rust': must be one of python, native, native-fmi2, native-fmi3"),
    "zero step": (("step = 0.01", "step = 0"), r"experiment.step = 0: the communication step must be > 0 s"),
    "negative step": (("step = 0.01", "step = -0.01"), r"experiment.step = -0.01: the communication step must be > 0"),
    "step not dividing the run": (("step = 0.01", "step = 0.3"), r"stop - start = 2.0 s is not a whole number of steps"),
    "unknown algorithm": (('"jacobi"', '"newton"'), r"experiment.algorithm = 'newton': must be one of gauss-seidel, jacobi"),
    "unknown parameter": (('gait = "wave"', 'gaits = "wave"'), r"instances.cpg.parameters.gaits: HexapodCpg has no "
                                                               r"variable 'gaits' \(did you mean 'gait'\?\)"),
    "start value for an output": (('gait = "wave"', "flexor_L1 = 1.0"), r"cpg.flexor_L1 is output; only parameters"),
    "parameter of the wrong type": (("update_period = 0.1", 'update_period = "fast"'),
                                    r"instances.cpg.parameters.update_period = 'fast': cpg.update_period is Real"),
    "record of a parameter": (('"obb.v_i"]', '"obb.r_i"]'), r"record.variables\[3\] 'obb.r_i': obb.r_i is a parameter"),
    "record pattern matching nothing": (('"obb.v_i"]', '"obb.x*"]'), r"record.variables\[3\] 'obb.x\*': matches no output"),
    "record interval not a multiple of the step": (("interval = 0.1", "interval = 0.015"),
                                                   r"record.interval = 0.015: must be a whole number of communication steps"),
    "a String not among its choices": (('gait = "wave"', 'gait = "galop"'),
                                       r"instances.cpg.parameters.gait = 'galop': cpg.gait must be one of wave, "
                                       r"tetrapod, tripod, medium \(the FMU's declared choices\)"),
    "an Integer below its min": (("dr_extensor = 0,", "dr_extensor = 0, r_flexor = 0,"),
                                 r"instances.cpg.parameters.r_flexor = 0: cpg.r_flexor must be >= 1 "
                                 r"\(the FMU's declared limits\)"),
    "a Real not above 0": (("update_period = 0.1", "update_period = 0.0"),
                           r"instances.cpg.parameters.update_period = 0.0: cpg.update_period must be > 0"),
    "a scheduled reversibility below its min": (("cpg.s_flexor = true, cpg.dr_flexor = -2", "cpg.r_flexor = 0"),
                                                r"schedule\[0\].set.cpg.r_flexor = 0: cpg.r_flexor must be >= 1"),
    "a scheduled input above its max": (
        ("[instances.obb]", '[instances.legs]\nfmu = "{build}/LegDynamics.fmu"\n'
                            'parameters = {{ command_threshold = 0.5 }}\n[instances.obb]'),
        r"schedule\[0\].set.legs.flexor_L1 = 1.5: legs.flexor_L1 must be in \[0.0, 1.0\]", "legs.flexor_L1 = 1.5"),
    "top-level key after a table": (('description = "hexapod CPG alone, one transition"\nconnections = []', ""),
                                    None),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_naming_file_entry_and_value(fmus, tmp_path, case):
    (old, new), pattern, *scheduled = BAD[case]
    if scheduled:  # a second instance, and a schedule entry of it
        text = GOOD.replace(old, new).replace("cpg.s_flexor = true, cpg.dr_flexor = -2", scheduled[0])
    elif pattern is None:  # connections after the [record] table lands inside it
        text = GOOD.replace(old, "") + 'connections = ["cpg.flexor_L1 -> obb.dr_i"]\n'
        pattern = r"record.connections: unknown entry .*must come before the first \[table\] in TOML"
    else:
        assert old in GOOD, old
        text = GOOD.replace(old, new)
    with pytest.raises(ValueError, match=pattern) as error:
        load_scenario(write(tmp_path, text))
    message = str(error.value)
    assert "\n" not in message and message.startswith(str(tmp_path / "scenario.toml"))


def test_cli_exits_2_before_any_fmu_is_loaded(fmus, tmp_path, capsys, monkeypatch):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    path = write(tmp_path, GOOD.replace("step = 0.01", "step = 0"))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("obbcpg run: ") and "experiment.step = 0" in err and err.count("\n") == 1
    assert os.listdir(tmp) == []
    assert main(["export-ssp", str(path)]) == 2


@pytest.mark.parametrize("flavour", ["python", "native-fmi2", "native-fmi3"])
def test_a_value_outside_the_declared_limits_is_exit_2_and_one_line_before_any_fmu_loads(
        fmus, native, tmp_path, capsys, monkeypatch, flavour):
    """Each flavour's modelDescription declares the limits the reader checks: no FMU extracted,
    no result written."""
    monkeypatch.chdir(tmp_path)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    folder = {"python": "{build}", "native-fmi2": "{build}/native/fmi2", "native-fmi3": "{build}/native/fmi3"}[flavour]
    for old, new, said in (('gait = "wave"', 'gait = "galop"', "cpg.gait must be one of wave, tetrapod"),
                           ("update_period = 0.1", "update_period = 0.1, r_flexor = 0", "cpg.r_flexor must be >= 1")):
        path = write(tmp_path, GOOD.replace("{build}", folder).replace(old, new))
        assert main(["run", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"obbcpg run: {path}: ") and said in err and err.count("\n") == 1, err
        assert os.listdir(tmp) == [] and not (tmp_path / "results").exists()


def test_unconnected_input_is_a_warning(fmus, tmp_path, capsys):
    text = GOOD.replace("parameters = {{ dr_i = 0, dr_j = 0, s_i = false, s_j = false }}", "")
    with pytest.warns(UserWarning) as warned:
        load_scenario(write(tmp_path, text))
    messages = sorted(str(w.message).split("scenario.toml: ")[1] for w in warned)
    assert messages == [f"input obb.{name} is not connected nor scheduled: it keeps its start value {start}"
                        for name, start in (("dr_i", 0), ("dr_j", 0), ("s_i", False), ("s_j", False))]
