"""ObbCpg.fmu and HexapodCpg.fmu: FMI conformance, agreement with the model core, isolation,
state, resources and bad input (docs/fmus.md)."""

import json
import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

from fmuhelp import Instance, extracted, refused_initialisation
from obbcpg.core.network import load
from obbcpg.core.simulate import simulate
from obbcpg.core.topology import OBB
from conftest import REPO

HEXAPOD = load(REPO / "models" / "hexapod.toml")
LEGS = HEXAPOD.legs
CPG_FMUS = ["ObbCpg", "HexapodCpg", "QuadrupedCpg"]
#: Checked by fmpy validate and fmutool here (LegDynamics in test_legdynamics_fmu.py).
CHECKED = CPG_FMUS + ["SignalTable"]


@pytest.mark.parametrize("name", CHECKED)
def test_fmpy_validate_finds_no_problems(fmus, name):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "fmpy"), "validate", str(fmus[name])],
                          capture_output=True, text=True)
    assert done.returncode == 0 and "No problems found" in done.stdout, done.stdout + done.stderr


@pytest.mark.parametrize("name", CHECKED)
def test_fmu_manipulation_toolbox_check_is_clean(fmus, name):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "fmutool"), "-input", str(fmus[name]), "-check"],
                          capture_output=True, text=True)
    text = done.stdout + done.stderr
    assert "compliant with FMI-2.0" in text and "No semantic error" in text, text
    assert "ERROR" not in text


@pytest.mark.parametrize("name", CHECKED)
def test_every_variable_has_a_description_and_reals_have_units(fmus, name):
    md = read_model_description(str(fmus[name]))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit, v.name
    with extracted(fmus[name]) as (folder, _):
        assert open(os.path.join(folder, "resources", "requirements.txt")).read().split() == ["numpy>=2.0"]


def test_obbcpg_variables_follow_the_public_contract(fmus):
    md = read_model_description(str(fmus["ObbCpg"]))
    got = {v.name: (v.causality, v.type, v.start) for v in md.modelVariables}
    assert got["r_i"] == ("parameter", "Integer", "3") and got["r_j"] == ("parameter", "Integer", "12")
    assert got["M_i_start"] == ("parameter", "Real", "0.66") and got["M_j_start"] == ("parameter", "Real", "0.34")
    assert got["update_period"] == ("parameter", "Real", "1")
    assert got["dr_i"][:2] == ("input", "Integer") and got["s_j"][:2] == ("input", "Boolean")
    for name in ("v_i", "v_j", "M_i", "M_j", "theta_i", "theta_j", "w_ij", "w_ji"):
        assert got[name][:2] == ("output", "Real")
    assert got["r_i_eff"][:2] == ("output", "Integer")


def test_hexapodcpg_variables_follow_the_public_contract(fmus):
    md = read_model_description(str(fmus["HexapodCpg"]))
    got = {v.name: (v.causality, v.type, v.start) for v in md.modelVariables}
    assert got["r_flexor"] == ("parameter", "Integer", "5") and got["r_extensor"] == ("parameter", "Integer", "1")
    assert got["gait"] == ("parameter", "String", "wave") and got["update_period"] == ("parameter", "Real", "0.1")
    for leg in LEGS:
        assert got[f"flexor_{leg}"][:2] == got[f"extensor_{leg}"][:2] == ("output", "Real")
    assert got["s_flexor"][:2] == ("input", "Boolean") and got["dr_extensor"][:2] == ("input", "Integer")


def last_update(times, period):
    return [math.floor(t / period + 1e-9) for t in times]


@pytest.mark.parametrize("step", [1.0, 0.37, 3.0])
def test_obbcpg_fmu_gives_the_exact_core_at_every_communication_point(fmus, step):
    exact = simulate(OBB, (3, 12), [("0.66", "0.34")], 100, exact=True)
    res = simulate_fmu(str(fmus["ObbCpg"]), stop_time=90, output_interval=step,
                       output=["v_i", "v_j", "M_i", "M_j"])
    k = last_update(res["time"], 1.0)
    assert res["time"][-1] == 90
    assert np.array_equal(res["v_i"], exact.v[k, 0].astype(float))
    assert np.array_equal(res["v_j"], exact.v[k, 1].astype(float))
    assert np.abs(res["M_i"] - exact.M[k, 0, 0]).max() < 1e-9
    assert np.abs(res["M_j"] - exact.M[k, 0, 1]).max() < 1e-9


def fig3_inputs():
    """dr_j = -9 with s_j switched on at t = 13 s: update 14 is the first under (3, 3)."""
    return np.array([(0.0, -9, False), (13.0, -9, False), (13.0, -9, True)],
                    dtype=[("time", float), ("dr_j", np.int32), ("s_j", np.bool_)])


def test_fig3_transition_through_the_inputs_matches_the_core(fmus):
    exact = simulate(OBB, (3, 12), [("0.66", "0.34")], 40, {14: (3, 3)}, exact=True)
    res = simulate_fmu(str(fmus["ObbCpg"]), stop_time=40, output_interval=1.0, input=fig3_inputs(),
                       output=["v_i", "v_j", "M_i", "M_j", "r_j_eff", "theta_i", "theta_j", "w_ij", "w_ji"])
    assert np.array_equal(res["v_i"], exact.v[:, 0]) and np.array_equal(res["v_j"], exact.v[:, 1])
    assert res["v_i"][14:24].tolist() == [0, 0, 0, 1, 0, 1, 0, 1, 0, 1]
    assert np.abs(res["M_i"] - exact.M[:, 0, 0]).max() < 1e-9
    assert res["r_j_eff"][13] == 12 and res["r_j_eff"][14] == 3
    assert (res["theta_i"][14], res["theta_j"][14], res["w_ij"][14], res["w_ji"][14]) == (1.0, 0.0, 0.3, 0.3)


def hexapod_run(fmu, preset, r, stop, inputs=None):
    names = [f"flexor_{leg}" for leg in LEGS] + [f"extensor_{leg}" for leg in LEGS]
    res = simulate_fmu(str(fmu), stop_time=stop, output_interval=0.1, input=inputs, output=names,
                       start_values={"gait": preset, "r_flexor": r[0], "r_extensor": r[1]})
    return np.column_stack([res[n] for n in names]), res


def core_legs(preset, updates, transitions=None):
    p = HEXAPOD.preset(preset)
    r = HEXAPOD.reversibilities(p.r_by_group)
    trace = simulate(HEXAPOD.topology, r, p.potentials, updates, transitions, exact=True)
    swing, stance = HEXAPOD.leg_arrays(trace.v)
    return np.hstack([swing, stance]).astype(float)


@pytest.mark.parametrize("preset", ["wave", "tetrapod", "tripod", "medium"])
def test_hexapodcpg_fmu_gives_the_network_core_for_each_preset(fmus, preset):
    r = HEXAPOD.preset(preset).r_by_group
    got, res = hexapod_run(fmus["HexapodCpg"], preset, (r["flexor"], r["extensor"]), 20.0)
    assert np.array_equal(last_update(res["time"], 0.1), range(201))
    assert np.array_equal(got, core_legs(preset, 200))


def test_hexapodcpg_fmu_follows_a_transition_schedule_through_its_inputs(fmus):
    # wave 5/1, then 3/1 from update 60 (t = 6 s), then 1/1 from update 120 (t = 12 s)
    inputs = np.array([(0.0, 0, False), (5.9, -2, True), (11.9, -4, True)],
                      dtype=[("time", float), ("dr_flexor", np.int32), ("s_flexor", np.bool_)])
    got, res = hexapod_run(fmus["HexapodCpg"], "wave", (5, 1), 20.0, inputs)
    r31 = HEXAPOD.reversibilities({"flexor": 3, "extensor": 1})
    r11 = HEXAPOD.reversibilities({"flexor": 1, "extensor": 1})
    assert np.array_equal(got, core_legs("wave", 200, {60: r31, 120: r11}))


NO_OBBCPG = textwrap.dedent("""
    import importlib.abc, json, sys
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "obbcpg" or name.startswith("obbcpg."):
                raise ImportError("obbcpg is not importable here")
    sys.meta_path.insert(0, Block())
    try:
        import obbcpg
        raise SystemExit("obbcpg imported")
    except ImportError:
        pass
    import numpy as np
    from fmpy import simulate_fmu
    args = json.loads(sys.argv[1])
    res = simulate_fmu(args["fmu"], stop_time=args["stop"], output_interval=args["step"],
                       start_values=args["start"], output=args["output"])
    print(json.dumps({n: res[n].tolist() for n in args["output"]}))
""")


@pytest.mark.parametrize("name, start, output, step", [
    ("ObbCpg", {"r_i": 4, "r_j": 7, "M_i_start": 0.3, "M_j_start": 0.7}, ["v_i", "v_j", "M_i", "M_j"], 1.0),
    ("HexapodCpg", {"gait": "tripod", "r_flexor": 1}, [f"flexor_{leg}" for leg in LEGS], 0.1),
])
def test_fmu_runs_the_same_in_a_python_that_cannot_import_obbcpg(fmus, name, start, output, step):
    args = {"fmu": str(fmus[name]), "stop": 12.0, "step": step, "start": start, "output": output}
    done = subprocess.run([sys.executable, "-c", NO_OBBCPG, json.dumps(args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    outside = json.loads(done.stdout)
    inside = simulate_fmu(args["fmu"], stop_time=12.0, output_interval=step, start_values=start, output=output)
    for n in output:
        assert outside[n] == inside[n].tolist(), n


def test_both_fmus_and_two_instances_run_together_in_one_process(fmus):
    with extracted(fmus["ObbCpg"]) as (obb_dir, obb_md), extracted(fmus["HexapodCpg"]) as (hex_dir, hex_md):
        a = Instance(obb_dir, obb_md, "a", {"r_i": 3, "r_j": 12})
        b = Instance(obb_dir, obb_md, "b", {"r_i": 5, "r_j": 2, "M_i_start": 0.2, "M_j_start": 0.8})
        h = Instance(hex_dir, hex_md, "cpg", {"gait": "tripod", "r_flexor": 1})
        seen = {"a": [], "b": [], "h": []}
        for n in range(30):
            for inst in (a, b):
                inst.fmu.doStep(currentCommunicationPoint=n * 1.0, communicationStepSize=1.0)
            h.fmu.doStep(currentCommunicationPoint=n * 0.1, communicationStepSize=0.1)
            seen["a"].append(a.get("v_i"))
            seen["b"].append(b.get("v_i"))
            seen["h"].append(h.get("flexor_L1"))
        for inst in (a, b, h):
            inst.free()
    expect_a = simulate(OBB, (3, 12), [(0.66, 0.34)], 30).v[1:, 0]
    expect_b = simulate(OBB, (5, 2), [(0.2, 0.8)], 30).v[1:, 0]
    assert seen["a"] == expect_a.astype(float).tolist()
    assert seen["b"] == expect_b.astype(float).tolist()
    assert seen["h"] == core_legs("tripod", 30)[1:, 0].tolist()


@pytest.mark.parametrize("name, output, step", [("ObbCpg", "M_i", 1.0), ("HexapodCpg", "flexor_R2", 0.1)])
def test_saved_state_replays_identically(fmus, name, output, step):
    with extracted(fmus[name]) as (folder, md):
        inst = Instance(folder, md, "s")
        for n in range(7):
            inst.fmu.doStep(n * step, step)
        saved = inst.fmu.getFMUstate()
        blob = inst.fmu.serializeFMUstate(saved)
        first = []
        for n in range(7, 40):
            inst.fmu.doStep(n * step, step)
            first.append(inst.get(output))
        inst.fmu.setFMUstate(saved)
        again = []
        for n in range(7, 40):
            inst.fmu.doStep(n * step, step)
            again.append(inst.get(output))
        inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(blob))
        third = []
        for n in range(7, 40):
            inst.fmu.doStep(n * step, step)
            third.append(inst.get(output))
        inst.fmu.freeFMUstate(saved)
        inst.free()
    assert first == again == third
    assert len(set(first)) > 1  # the output moves over the replayed span


@pytest.mark.parametrize("name, start, message", [
    ("ObbCpg", {"r_i": 0}, "ObbCpg 'bad': r_i = 0: a reversibility must be >= 1; initialisation refused"),
    ("ObbCpg", {"r_j": -3}, "ObbCpg 'bad': r_j = -3: a reversibility must be >= 1; initialisation refused"),
    ("ObbCpg", {"update_period": 0.0}, "ObbCpg 'bad': update_period = 0.0: must be a finite number of seconds > 0"),
    ("ObbCpg", {"M_i_start": float("nan")}, "ObbCpg 'bad': M_i_start = nan: must be a finite number"),
    ("HexapodCpg", {"r_flexor": 0}, "HexapodCpg 'bad': reversibility.flexor = 0: a reversibility must be >= 1"),
    ("HexapodCpg", {"update_period": -0.1}, "HexapodCpg 'bad': update_period = -0.1: must be a finite number"),
    ("HexapodCpg", {"gait": "gallop"}, "no preset 'gallop'; valid presets: wave, tetrapod, tripod, medium"),
])
def test_bad_parameters_fail_initialisation_with_a_logged_message(fmus, name, start, message):
    """pythonfmu cannot fail exitInitializationMode without corrupting the host (docs/internals.md):
    the error is logged there and every doStep is refused."""
    logged_at_init, refused = refused_initialisation(fmus[name], start, 1.0)
    assert len(logged_at_init) == 1 and message in logged_at_init[0], logged_at_init
    assert "\n" not in logged_at_init[0]
    assert refused == [logged_at_init[0] + "; no step is possible"]


@pytest.mark.parametrize("name, step, inputs, outputs, message", [
    ("ObbCpg", 1.0, {"dr_j": -12, "s_j": True}, ["v_i", "v_j", "M_i", "M_j", "r_j_eff"],
     "ObbCpg 'x': effective r_j = 0 at t = 5 s; a reversibility must be >= 1; step from t = 4 s refused, state kept"),
    ("HexapodCpg", 0.1, {"dr_flexor": -5, "s_flexor": True}, [f"flexor_{leg}" for leg in LEGS] + ["r_flexor_eff"],
     "HexapodCpg 'x': effective r_flexor = 0 at t = 0.5 s; a reversibility must be >= 1; step from t = 0.4 s refused"),
])
def test_an_effective_reversibility_below_one_refuses_the_step_and_keeps_the_state(fmus, name, step, inputs, outputs, message):
    with extracted(fmus[name]) as (folder, md):
        inst = Instance(folder, md, "x")
        for n in range(4):
            inst.fmu.doStep(n * step, step)
        before = [inst.get(o) for o in outputs]
        for key, value in inputs.items():
            inst.set(key, value)
        with pytest.raises(FMICallException):
            inst.fmu.doStep(4 * step, step)
        after = [inst.get(o) for o in outputs]
        errors = [m for status, m in inst.log if status == 3]
        inst.fmu.freeInstance()
    assert before == after
    assert errors == [e for e in errors if message in e] and len(errors) == 1, inst.log


def test_updates_count_from_the_start_time_of_the_experiment(fmus):
    """With setupExperiment(startTime = 5 s), update k happens at 5 + k * update_period."""
    exact = simulate(OBB, (3, 12), [("0.66", "0.34")], 20, exact=True)
    res = simulate_fmu(str(fmus["ObbCpg"]), start_time=5.0, stop_time=25.0, output_interval=1.0, output=["v_i", "M_i"])
    assert res["time"][0] == 5.0
    assert np.array_equal(res["v_i"], exact.v[:, 0].astype(float))
    assert np.abs(res["M_i"] - exact.M[:, 0, 0]).max() < 1e-9
