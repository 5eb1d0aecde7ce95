"""`make bench`: co-simulation speed against fmpy's SSP master and a monolithic loop, and scaling.

    .venv/bin/python bench/run.py                 # the full benchmark, writes bench/results.md
    .venv/bin/python bench/run.py --smoke --out X # tiny sizes, as tests/test_bench.py runs it

Benchmarks, each repeated (medians with min-max; the runs of one repeat are interleaved so
that the load of a shared machine falls on all of them alike):
1. hexapod_transitions exported to SSP: our runner (Jacobi, initial_exchange = false, the same
   FMUs and steps) against `fmpy.ssp.simulation.simulate_ssp`; traces checked identical.
2. the same scenario against the monolithic in-process loop of the same core (bench/monolithic.py);
   traces checked identical.
3. FastCpg cost per update on generated ring networks of N legs (bench/scaling.py), and the
   log-log least-squares growth exponent.
4. one co-simulation step taken apart: each FMU's doStep, the get/set calls, the master's own
   work, the model cores' share (bench/stepprofile.py).
5. libcosim (libcosimpy's C++ master) on the same .ssp and FMUs against our runner with the
   same semantics (Jacobi with initial exchange), one run each (load, step, record); traces
   checked identical.
6. sweep throughput: runs per second on 1 and 2 Dask worker processes and on 1 and 2 bare
   processes (the machine's ceiling), and the overhead per run against a plain loop over the
   same runs (bench/sweep.py; --repeats, smoke 1); rows checked identical.
7. the native flavour (bench/native.py): each FMU's doStep native (FMI 2, FMI 3) against
   Python; hexapod_transitions with our master on native FMI 2 and FMI 3 FMUs (interleaved
   with benchmark 1's runs on the Python FMUs) and with simulate_ssp on the same native FMI 2
   FMUs (traces checked identical); the native step taken apart as in 4.
8. the physical plant (bench/physics.py): MujocoHexapod's doStep (Python flavour, and each
   native flavour built) against LegDynamics', and the real-time factor of mujoco_transitions.
A failed trace check exits 1.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent
sys.path.insert(0, str(BENCH))

import cmaster  # noqa: E402
import monolithic  # noqa: E402
import native  # noqa: E402
import physics  # noqa: E402
import scaling  # noqa: E402
import stepprofile  # noqa: E402
import sweep as sweepbench  # noqa: E402
from obbcpg.core.fast import FastCpg  # noqa: E402
from obbcpg.cosim.master import Master  # noqa: E402
from obbcpg.cosim.scenario import load_scenario  # noqa: E402
from obbcpg.cosim.ssp import export_ssp, simulate_exported  # noqa: E402

SCENARIO = REPO / "scenarios" / "hexapod_transitions.toml"
GOALS = {"ssp": 5.0, "mono": 1.3, "exponent": 1.1, "native": 10.0, "native_ssp": 10.0, "c_step": 1.3, "c_whole": 1.5}


class CheckFailed(Exception):
    """A traces-identical check did not hold."""


def scenario_for(stop: float | None, folder: Path, fmus: Path = REPO / "build", flavour: str = "python"):
    """hexapod_transitions with the FMUs of folder `fmus` in a flavour (python, native-fmi2,
    native-fmi3), or the same three gaits compressed to `stop` s (a third each)."""
    text = physics.compressed(SCENARIO.read_text(), stop)
    path = folder / "hexapod_transitions_bench.toml"
    path.write_text(re.sub(r'^fmu = "(\w+)"$', rf'fmu = "{fmus.resolve()}/\1.fmu"', text, flags=re.MULTILINE))
    return load_scenario(path, fmus=flavour)


def spread(values: list[float]) -> tuple[float, float, float]:
    return statistics.median(values), min(values), max(values)


# -- 1 and 2: the co-simulation against fmpy's SSP master and the monolithic loop -------------
def ours(scenario, kernel: bool | None = None):
    """(result, setup s, stepping loop s, whole s) of our Jacobi runner without initial exchange
    (`kernel`: as Master's; the default steps native FMUs in the C kernel)."""
    t0 = time.perf_counter()
    with Master(scenario, "jacobi", False, log=None, kernel=kernel) as master:
        t1 = time.perf_counter()
        result = master.run()
        t2 = time.perf_counter()
    return result, t1 - t0, t2 - t1, time.perf_counter() - t0


def check_same_as_fmpy(scenario, result, theirs) -> None:
    """fmpy's row n holds the values after the step from t_n (our row n + 1); compare every column."""
    n = scenario.steps
    if len(theirs) < n or not np.allclose(theirs["time"][:n], result.times()[:n], rtol=0, atol=1e-9):
        raise CheckFailed("simulate_ssp: not the same communication points")
    for name in result.names:
        if not np.array_equal(np.asarray(theirs[name][:n], dtype=float), result.column(name)[1:n + 1]):
            raise CheckFailed(f"simulate_ssp differs from our runner in {name}")


def cosimulation(scenario, repeats: int, folder: Path, natives: dict | None = None) -> dict:
    """Benchmarks 1 and 2, and with `natives` (flavour -> the scenario on native FMUs) the whole
    native runs of benchmark 7 in the same repeats."""
    ssp = export_ssp(scenario, folder / f"{scenario.name}.ssp")
    times = {"ours": [], "ours_setup": [], "ours_loop": [], "fmpy": [], "mono": []}
    native_ssp = export_ssp(natives["native-fmi2"], folder / "native.ssp") if natives else None
    anchor = cmaster.build(folder) if natives else None
    for _ in range(repeats):
        if natives:
            native_whole_runs(natives, native_ssp, times, anchor)
        result, setup, loop, total = ours(scenario)
        times["ours"].append(total)
        times["ours_setup"].append(setup)
        times["ours_loop"].append(loop)
        t0 = time.perf_counter()
        theirs = simulate_exported(scenario, ssp)
        times["fmpy"].append(time.perf_counter() - t0)
        check_same_as_fmpy(scenario, result, theirs)
        t0 = time.perf_counter()
        mono = monolithic.run(scenario)
        times["mono"].append(time.perf_counter() - t0)
        times.setdefault("mono_loop", []).append(mono.seconds)
        different = monolithic.differences(mono, result)
        if different:
            raise CheckFailed(f"the monolithic loop differs from the co-simulation in {', '.join(different)}")
    out = {key: spread(values) for key, values in times.items()}
    out["ssp_ratios"] = spread([f / o for f, o in zip(times["fmpy"], times["ours"])])
    out["mono_ratios"] = spread([o / m for o, m in zip(times["ours"], times["mono"])])
    out["mono_loop_ratios"] = spread([o / m for o, m in zip(times["ours_loop"], times["mono_loop"])])
    if natives:
        for flavour in natives:
            out[f"{flavour}_ratios"] = spread([p / n for p, n in zip(times["ours"], times[flavour])])
            for key, c_key in (("loop", "c_step"), ("", "c_whole")):
                mine = times[f"{flavour}_{key}" if key else flavour]
                out[f"{flavour}_{c_key}_ratios"] = spread([o / c for o, c in zip(mine, times[f"{flavour}_{c_key}"])])
            out[f"{flavour}_kernel_ratios"] = spread([p / k for p, k in zip(times[f"{flavour}_py_loop"],
                                                                             times[f"{flavour}_loop"])])
        out["native_ssp_ratios"] = spread([f / n for f, n in zip(times["native_ssp"], times["native-fmi2"])])
    out["steps"] = scenario.steps
    return out


def native_whole_runs(natives: dict, ssp: Path, times: dict, anchor: Path | None) -> None:
    """One repeat of the native whole runs: our master (Jacobi, no initial exchange) on each
    flavour with the C kernel and with its Python loop, the bench's C master (cmaster.c, if a
    compiler is there), simulate_ssp on FMI 2; all their traces equal, FMI 2's and FMI 3's too."""
    results = {}
    for flavour, scenario in natives.items():
        for suffix, kernel in (("", True), ("_py", False)):
            result, setup, loop, total = ours(scenario, kernel)
            times.setdefault(f"{flavour}{suffix}", []).append(total)
            times.setdefault(f"{flavour}{suffix}_setup", []).append(setup)
            times.setdefault(f"{flavour}{suffix}_loop", []).append(loop)
            if suffix:
                if not np.array_equal(result.values, results[flavour].values):
                    raise CheckFailed(f"{flavour}: the C kernel's trace differs from the Python loop's")
            else:
                results[flavour] = result
        if anchor is not None:
            c = cmaster.run(anchor, scenario, "jacobi", False)
            if not np.array_equal(c["rows"], results[flavour].values):
                raise CheckFailed(f"{flavour}: the C master's trace differs from ours")
            times.setdefault(f"{flavour}_c_step", []).append(c["stepping"])
            times.setdefault(f"{flavour}_c_whole", []).append(c["whole"])
            times.setdefault(f"{flavour}_c_inside", []).append(c["load"] + c["stepping"] + c["write"])
    t0 = time.perf_counter()
    theirs = simulate_exported(natives["native-fmi2"], ssp)
    times.setdefault("native_ssp", []).append(time.perf_counter() - t0)
    check_same_as_fmpy(natives["native-fmi2"], results["native-fmi2"], theirs)
    if not np.array_equal(results["native-fmi2"].values, results["native-fmi3"].values):
        raise CheckFailed("the native FMI 3 run differs from the native FMI 2 run")


# -- 5: libcosim --------------------------------------------------------------------------
def libcosim_vs_ours(scenario, folder: Path) -> dict:
    """One run each: libcosim from the exported .ssp (in a subprocess, timing its run() alone)
    and our runner, Jacobi with initial exchange; traces checked identical."""
    ssp = export_ssp(scenario, folder / f"{scenario.name}_libcosim.ssp")
    out = folder / "libcosim.csv"
    done = subprocess.run([sys.executable, "-m", "obbcpg.cosim.libcosim", str(scenario.path), str(out), "--ssp",
                           str(ssp), "--seconds"], capture_output=True, text=True)
    if not out.is_file():
        raise CheckFailed(f"libcosim: {done.stderr.strip()[-500:]}")
    theirs = float(done.stdout.split("libcosim run:")[1].split()[0])
    t0 = time.perf_counter()
    with Master(scenario, "jacobi", True, log=None) as master:
        result = master.run()
    mine = time.perf_counter() - t0
    lines = out.read_text().splitlines()
    names = lines[0].split(",")[1:]
    values = np.array([line.split(",")[1:] for line in lines[1:]], dtype=float)
    outputs = [name for name in names if scenario.variable(name).causality == "output"]  # inputs: seen at other moments
    for name in outputs:
        if not np.array_equal(values[:, names.index(name)], result.column(name)):
            raise CheckFailed(f"libcosim differs from our Jacobi runner in {name}")
    return {"libcosim": theirs, "ours": mine, "ratio": theirs / mine, "signals": len(outputs)}


# -- 3: network scaling ----------------------------------------------------------------------
def per_update(legs: int, updates: int, repeats: int) -> tuple[float, float, float]:
    """Seconds per FastCpg.step() on the ring network of `legs` legs (median, min, max over repeats)."""
    topology, r, potentials = scaling.ring_network(legs)
    samples = []
    for _ in range(repeats):
        cpg = FastCpg(topology, r, potentials)
        t0 = time.perf_counter()
        for _ in range(updates):
            cpg.step()
        samples.append((time.perf_counter() - t0) / updates)
        fired = cpg.v.sum()
        if not 0 < fired < len(topology.neurons):  # the two colours take turns
            raise CheckFailed(f"ring network of {legs} legs: {fired} of {len(topology.neurons)} neurons fire")
    return spread(samples)


def network_scaling(sizes: list[int], updates: int, repeats: int) -> dict:
    rows = {n: per_update(n, updates, repeats) for n in sizes}
    slope = float(np.polyfit(np.log(sizes), np.log([rows[n][0] for n in sizes]), 1)[0])
    return {"rows": rows, "exponent": slope}


# -- 4: one step taken apart -----------------------------------------------------------------
def call_profile(scenario, loop_seconds: float, empty_calls: int) -> dict:
    """us per step: each FMI call (timed), all of them, the untimed loop, the master's own work
    (the difference), and one FMI call that moves no value."""
    calls = stepprofile.timed_calls(scenario)
    _, legs = monolithic.instances(scenario)
    empty = stepprofile.empty_call(scenario, legs, empty_calls)
    us = {name: 1e6 * total / scenario.steps for name, total in calls.items()}
    loop = 1e6 * loop_seconds / scenario.steps
    fmi = sum(us.values())
    return {"calls": us, "loop": loop, "master": loop - fmi, "fmi": fmi, "empty": 1e6 * empty}


def step_profile(scenario, cosim: dict) -> dict:
    profile = call_profile(scenario, cosim["ours_loop"][0], 200 if scenario.steps < 1000 else 5000)
    mono = monolithic.run(scenario, timers=True)
    steps = scenario.steps
    return {**profile, "core": {name: 1e6 * s / steps for name, s in mono.core_seconds.items()},
            "fmpy": 1e6 * cosim["fmpy"][0] / steps, "mono": 1e6 * cosim["mono_loop"][0] / steps}


# -- report ----------------------------------------------------------------------------------
def machine() -> dict[str, str]:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return {"date": datetime.datetime.now().strftime("%Y-%m-%d %H:%M"), "cpu": f"{cpu} ({os.cpu_count()} cores)",
            "python": platform.python_version(), "numpy": np.__version__, "fmpy": version("fmpy"),
            "pythonfmu": version("pythonfmu"), "load": f"{load:.2f}"}


def fmt(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.3f} s"


def us(seconds: float) -> str:
    return f"{seconds * 1e6:.2f} us"


def anchor_report(c: dict, nat: dict) -> list[str]:
    """Our master's native step and whole run against the bench's C master, in the same repeats."""
    steps, g = c["steps"], GOALS
    lines = ["", "Our master against the limit: `bench/cmaster.c`, a C master over the same native FMUs with the same "
             "semantics (Jacobi, no initial exchange; batched gets and sets, a set only on a change, as ours), its "
             "trace equal to ours bit for bit, in the same repeats. Per communication step (us): our stepping (the "
             "whole `run()`: plan, steps, records) with the C kernel and with the Python loop, the C master's "
             "stepping loop, and the sum of the two FMUs' doSteps alone (the table above):", "",
             "| | FMI 2 | FMI 3 | goal | met |", "|---|---|---|---|---|"]

    def per_step(key):
        return [1e6 * c[f"{f}_{key}"][0] / steps for f in native.FLAVOURS]

    def row(label, values, goal="", met=""):
        return f"| {label} | {values[0]} | {values[1]} | {goal} | {met} |"

    do_steps = [sum(statistics.median(nat["do_step"][n][f]) for n in ("HexapodCpg", "LegDynamics"))
                for f in native.FLAVOURS]
    kernel, python, anchor = per_step("loop"), per_step("py_loop"), per_step("c_step")
    step_ratio = [c[f"{f}_c_step_ratios"] for f in native.FLAVOURS]
    whole_ratio = [c[f"{f}_c_whole_ratios"] for f in native.FLAVOURS]
    ok = lambda ratios, goal: "yes" if all(r[0] <= goal for r in ratios) else "no"  # noqa: E731
    lines += [row("the FMUs' doSteps alone (cpg + legs)", [f"{x:.2f}" for x in do_steps]),
              row("C master, stepping loop", [f"{x:.2f}" for x in anchor]),
              row("ours, C kernel (after)", [f"{x:.2f}" for x in kernel]),
              row("ours, Python loop (before)", [f"{x:.2f}" for x in python]),
              row("**ours (C kernel) / C master, per step**",
                  [f"**{r[0]:.2f}x** ({r[1]:.2f} - {r[2]:.2f})" for r in step_ratio], f"<= {g['c_step']}x",
                  ok(step_ratio, g["c_step"])),
              row("ours (Python loop) / C master, per step", [f"{p / a:.2f}x" for p, a in zip(python, anchor)]),
              row("Python loop / C kernel, per step", [f"{c[f'{f}_kernel_ratios'][0]:.2f}x" for f in native.FLAVOURS]),
              row("ours (C kernel) / the doSteps alone", [f"{k / d:.2f}x" for k, d in zip(kernel, do_steps)]),
              row("whole run, ours (extract, load, run, free; C kernel)",
                  [fmt(c[f][0]) for f in native.FLAVOURS]),
              row("whole run, ours with the Python loop (before)", [fmt(c[f"{f}_py"][0]) for f in native.FLAVOURS]),
              row("whole run, C master (extract in Python, the process: start, load, run, write the rows, free; "
                  "remove the folder)",
                  [fmt(c[f"{f}_c_whole"][0]) for f in native.FLAVOURS]),
              row("of which the C master's own load + run + write", [fmt(c[f"{f}_c_inside"][0])
                                                                     for f in native.FLAVOURS]),
              row("**whole run, ours / C master**", [f"**{r[0]:.2f}x** ({r[1]:.2f} - {r[2]:.2f})"
                                                     for r in whole_ratio], f"<= {g['c_whole']}x",
                  ok(whole_ratio, g["c_whole"]))]
    return lines


def native_report(cosim: dict, nat: dict | None, repeats: int) -> list[str]:
    """Section 7: the native flavour against the Python flavour."""
    lines = ["", "## 7. The native flavour (C; FMI 2 and FMI 3) against the Python flavour", ""]
    if nat is None:
        return lines + ["Not measured: the native FMUs are not built (no C compiler; `obbcpg build` says so)."]
    c, g = cosim, GOALS
    lines += [f"Each FMU's doStep alone (the binary's doStep as our master calls it, h = {native.H} s), us per call, "
              f"median [min - max] of {repeats}:", "",
              "| FMU | Python | native FMI 2 | native FMI 3 | Python / native FMI 2 |", "|---|---|---|---|---|"]
    for name, flavours in nat["do_step"].items():
        py, n2, n3 = (spread(flavours[f]) for f in ("python", *native.FLAVOURS))
        lines.append(f"| {name} | {py[0]:.1f} [{py[1]:.1f} - {py[2]:.1f}] | {n2[0]:.3f} [{n2[1]:.3f} - {n2[2]:.3f}] "
                     f"| {n3[0]:.3f} [{n3[1]:.3f} - {n3[2]:.3f}] | {py[0] / n2[0]:.0f}x |")

    def met(ratio, goal):
        return "yes" if ratio >= goal else f"no: short by a factor {goal / ratio:.2f}"

    python = c["ours"][0]
    lines += ["", "hexapod_transitions, whole runs (load, run, free) in the repeats of benchmark 1, interleaved:", "",
              "| run | median [min - max] | ratio | goal | met |", "|---|---|---|---|---|",
              f"| our master, Python FMUs (benchmark 1) | {fmt(python)} [{fmt(c['ours'][1])} - {fmt(c['ours'][2])}] "
              f"| 1 | | |"]
    for flavour in native.FLAVOURS:
        ratio = python / c[flavour][0]
        lines.append(f"| our master, native {flavour[-4:].upper()} | {fmt(c[flavour][0])} [{fmt(c[flavour][1])} - "
                     f"{fmt(c[flavour][2])}] | **{ratio:.1f}x** faster (per repeat {c[f'{flavour}_ratios'][1]:.1f} - "
                     f"{c[f'{flavour}_ratios'][2]:.1f}) | >= {g['native']}x | {met(ratio, g['native'])} |")
    ssp = c["native_ssp"][0] / c["native-fmi2"][0]
    lines.append(f"| fmpy simulate_ssp, native FMI 2 (traces identical to ours) | {fmt(c['native_ssp'][0])} "
                 f"[{fmt(c['native_ssp'][1])} - {fmt(c['native_ssp'][2])}] | ours **{ssp:.1f}x** faster (per repeat "
                 f"{c['native_ssp_ratios'][1]:.1f} - {c['native_ssp_ratios'][2]:.1f}) | >= {g['native_ssp']}x | "
                 f"{met(ssp, g['native_ssp'])} |")
    lines += anchor_report(c, nat)
    p2, p3 = (nat["profile"][f] for f in native.FLAVOURS)
    lines += ["", "One native communication step of our Python loop taken apart (us per step; as in 4):", "",
              "| where | FMI 2 | FMI 3 |", "|---|---|---|"]
    for name in sorted(p2["calls"]):
        lines.append(f"| {name} (FMI call, timed) | {p2['calls'][name]:.2f} | {p3['calls'][name]:.2f} |")
    lines += [f"| all FMI calls | {p2['fmi']:.2f} | {p3['fmi']:.2f} |",
              f"| master's own work (untimed loop - FMI calls) | {p2['master']:.2f} | {p3['master']:.2f} |",
              f"| our stepping loop, untimed | {p2['loop']:.2f} | {p3['loop']:.2f} |",
              f"| one FMI call that moves no value (get of zero Reals on the legs) | {p2['empty']:.2f} | "
              f"{p3['empty']:.2f} |"]
    steps = sum(v for k, v in p2["calls"].items() if k.endswith("doStep"))
    ncalls = len(p2["calls"])
    fmpy_step = 1e6 * c["native_ssp"][0] / c["steps"]
    lines += ["", "What bounds them:", "",
              f"- With native FMUs the models are no longer the cost: the doSteps take {steps:.2f} us of our "
              f"{p2['loop']:.2f} us per step. The rest is Python: {ncalls} ctypes calls at about {p2['empty']:.2f} us "
              f"each before they move a value ({ncalls * p2['empty']:.2f} us), the values' transfer, and the master's "
              f"own loop ({p2['master']:.2f} us: the input comparison, the record copy, the loop itself). Against the "
              f"Python FMUs the whole run gains what their doSteps and pythonfmu's per-call layers cost; a master "
              f"without Python's per-call cost (C) would be needed to go much further.",
              f"- simulate_ssp pays the same doSteps but makes one fmpy-wrapped Python call per connector and value "
              f"and step: {fmpy_step:.1f} us per step against our {p2['loop']:.2f} us; that is the ratio's bound.",
              f"- FMI 3 makes the same calls as FMI 2, each get and set with one argument more (nValues) and doStep "
              f"with four more (its result pointers), all ctypes objects made once; its stepping loop took "
              f"{p3['loop']:.2f} us per step against FMI 2's {p2['loop']:.2f}, and its set-up "
              f"(extract, load, instantiate, initialise) takes {fmt(c['native-fmi3_setup'][0])} against "
              f"{fmt(c['native-fmi2_setup'][0])} (fmpy binds each FMI function through inspect at load: 75 for "
              f"FMI 3, 44 for FMI 2)."]
    return lines


def report(args, info, cosim, scale, prof, lc, sweep, nat=None, plant=None) -> str:
    c, g = cosim, GOALS
    ssp_ratio = c["fmpy"][0] / c["ours"][0]
    mono_ratio = c["ours"][0] / c["mono"][0]
    loop_ratio = c["ours_loop"][0] / c["mono_loop"][0]
    ssp_met = "yes" if ssp_ratio >= g["ssp"] else f"no: short by a factor {g['ssp'] / ssp_ratio:.2f}"
    mono_met = "yes" if mono_ratio <= g["mono"] else f"no: {100 * (mono_ratio / g['mono'] - 1):.0f} % over"
    lines = [
        "# Benchmarks (`make bench`)",
        "",
        f"{info['date']}; {info['cpu']}; Python {info['python']}, numpy {info['numpy']}, fmpy {info['fmpy']}, "
        f"pythonfmu {info['pythonfmu']}; load average {info['load']} at the start. "
        f"{args.repeats} repeats, median [min - max]; {c['steps']} communication steps of hexapod_transitions"
        f"{' (smoke: shortened)' if args.smoke else ''}.",
        "",
        "| benchmark | median [min - max] | goal | met |",
        "|---|---|---|---|",
        f"| 1. our runner (Jacobi, no initial exchange), whole run | {fmt(c['ours'][0])} [{fmt(c['ours'][1])} - "
        f"{fmt(c['ours'][2])}] | | |",
        f"| 1. fmpy `simulate_ssp`, same .ssp, whole run | {fmt(c['fmpy'][0])} [{fmt(c['fmpy'][1])} - "
        f"{fmt(c['fmpy'][2])}] | | |",
        f"| 1. **simulate_ssp / ours** (traces identical) | **{ssp_ratio:.2f}x** (per repeat "
        f"{c['ssp_ratios'][1]:.2f} - {c['ssp_ratios'][2]:.2f}) | >= {g['ssp']}x | {ssp_met} (bounds below) |",
        f"| 2. monolithic loop, whole run | {fmt(c['mono'][0])} [{fmt(c['mono'][1])} - {fmt(c['mono'][2])}] | | |",
        f"| 2. **ours / monolithic**, whole runs (traces identical) | **{mono_ratio:.2f}x** (per repeat "
        f"{c['mono_ratios'][1]:.2f} - {c['mono_ratios'][2]:.2f}) | <= {g['mono']}x | {mono_met} (bounds below) |",
        f"| 2. ours / monolithic, stepping loops only (setup: ours {fmt(c['ours_setup'][0])}) | "
        f"{loop_ratio:.2f}x (per repeat {c['mono_loop_ratios'][1]:.2f} - {c['mono_loop_ratios'][2]:.2f}) | | |",
    ]
    for n, (med, lo, hi) in scale["rows"].items():
        lines.append(f"| 3. FastCpg.step(), ring of {n} legs ({2 * n} neurons, {2 * n} edges) | {us(med)} "
                     f"[{us(lo)} - {us(hi)}] per update | | |")
    e = scale["exponent"]
    lines.append(f"| 3. **growth exponent** (log-log fit over N = {', '.join(map(str, scale['rows']))}) | "
                 f"**{e:.2f}** | <= {g['exponent']} | {'yes' if e <= g['exponent'] else 'no'} |")
    lines += sweepbench.report_lines(sweep)
    p = prof
    _, legs = monolithic.instances(args.scenario)
    legs_extra = p["calls"][f"{legs} doStep"] - p["core"]["legs"] - p["core"]["record"]
    lines += ["", "## 4. One communication step taken apart (us per step, medians of the runs above)", "",
              "| where | us / step |", "|---|---|"]
    for name, value in sorted(p["calls"].items()):
        lines.append(f"| {name} (FMI call, timed) | {value:.1f} |")
    lines += [f"| all FMI calls | {p['fmi']:.1f} |",
              f"| master's own work (untimed loop - FMI calls) | {p['master']:.1f} |",
              f"| our stepping loop, untimed | {p['loop']:.1f} |",
              f"| of the doSteps: model cores alone (monolithic loop, timed): CPG {p['core']['cpg']:.1f}, "
              f"legs {p['core']['legs']:.1f} | {p['core']['cpg'] + p['core']['legs']:.1f} |",
              f"| legs doStep beyond the leg core and its outputs (the monolithic loop's recording, "
              f"{p['core']['record']:.1f}): FMU wrapper, pythonfmu's C++ layer, the same code running slower "
              f"inside the FMU | {legs_extra:.1f} |",
              f"| monolithic loop (cores + coupling + recording) | {p['mono']:.1f} |",
              f"| fmpy simulate_ssp, whole run / steps | {p['fmpy']:.1f} |"]
    shared = sum(v for k, v in p["calls"].items() if k.endswith("doStep"))
    ncalls = len(p["calls"])
    g = GOALS["ssp"]
    need = ((p["fmpy"] - shared) - g * (p["loop"] - shared)) / (g - 1)
    floor = ncalls * p["empty"]
    lines += ["", "What bounds the ratios:", "",
              f"- Both masters pay the FMUs' doSteps, {shared:.1f} us per step. fmpy's own work is then about "
              f"{p['fmpy'] - shared:.1f} us per step (it makes one get or set call per connector and value), ours "
              f"{p['loop'] - shared:.1f} us (gets, sets, master). Even a master that cost nothing could not be "
              f"more than {p['fmpy'] / shared:.1f}x faster than simulate_ssp here. With both masters' own work as it "
              f"is, a {g}x gap needs doSteps of at most (F - {g} O) / {g - 1} = {need:.1f} us per step "
              f"(F, O: fmpy's and our own work per step){' -- impossible' if need <= 0 else ''}.",
              f"- An FMI call that moves no value (fmi2GetReal of zero variables on the legs) costs "
              f"{p['empty']:.1f} us: ctypes, pythonfmu's C++ layer (GIL, Python call, log buffer), its Python "
              f"method. Our Jacobi step makes {ncalls} calls (the rows above), so {floor:.1f} us per step are fixed "
              f"by the FMI path alone, {100 * floor / p['mono']:.0f} % of the monolithic loop's "
              f"{p['mono']:.1f} us: co-simulation / monolithic cannot go below about "
              f"{(p['mono'] + floor) / p['mono']:.2f}x with these FMUs, and the values' own transfer, the FMU "
              f"wrappers and the master come on top."]
    steps = c["steps"]
    lines += ["", "## 5. libcosim, the same .ssp and FMUs, one run each", "",
              "| master | whole run (load, step, record) |", "|---|---|",
              f"| libcosim {version('libcosimpy')} (C++ fixed-step master, from the .ssp) | {fmt(lc['libcosim'])} |",
              f"| our runner, Jacobi with initial exchange (libcosim's semantics) | {fmt(lc['ours'])} |",
              f"| **libcosim / ours** (identical outputs, {lc['signals']} signals) | **{lc['ratio']:.2f}x** |", "",
              f"Goal: ours at least as fast as libcosim: {'met' if lc['ratio'] >= 1 else 'not met'}.", "",
              "What bounds it: per step (whole run / steps, loading included) libcosim takes "
              f"{1e6 * lc['libcosim'] / steps:.0f} us, ours {1e6 * lc['ours'] / steps:.0f} us, and "
              f"{shared:.1f} us of each are the same FMUs' doSteps. So libcosim's own work is about "
              f"{1e6 * lc['libcosim'] / steps - shared:.0f} us per step, ours "
              f"{1e6 * lc['ours'] / steps - shared:.0f} us. Not taken apart here: libcosim steps each FMU on "
              f"a worker thread (every call into a Python FMU then takes the GIL from a thread without a "
              f"Python thread state) and gets and sets values per FMU and per variable type (calls not "
              f"counted here; ours: {ncalls} per step in all). With Python FMUs the doSteps bound any master's gain: "
              f"none could run this scenario faster than {shared:.0f} us per step."]
    lines += native_report(cosim, nat, args.repeats)
    if plant is not None:
        lines += physics.report_lines(*plant, statistics.median)
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--smoke", action="store_true", help="tiny sizes: checks that everything runs")
    parser.add_argument("--repeats", type=int, help="repeats per benchmark (default 5; smoke 2)")
    parser.add_argument("--out", type=Path, help="results file (default bench/results.md; smoke: none)")
    parser.add_argument("--fmus", type=Path, default=REPO / "build", help="folder of the FMUs (default build/)")
    parser.add_argument("--no-build", action="store_true", help="use the FMUs already in --fmus")
    args = parser.parse_args(argv)
    args.repeats = args.repeats or (2 if args.smoke else 5)
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats}: must be >= 1")
    out = args.out if args.out or args.smoke else BENCH / "results.md"
    if not args.no_build:
        done = subprocess.run([sys.executable, "-m", "obbcpg.cli", "build", "--build-dir", str(args.fmus)],
                              capture_output=True, text=True)
        if done.returncode:
            print(done.stderr, file=sys.stderr, end="")
            return done.returncode
    info = machine()
    with tempfile.TemporaryDirectory(prefix="obbcpg-bench-") as folder:
        try:
            stop = 0.6 if args.smoke else None
            scenario = args.scenario = scenario_for(stop, Path(folder), args.fmus)
            natives = {f: scenario_for(stop, Path(folder), args.fmus, f) for f in native.FLAVOURS} \
                if native.built(args.fmus) else None
            cosim = cosimulation(scenario, args.repeats, Path(folder), natives)
            scale = network_scaling([4, 6, 8] if args.smoke else [6, 60, 600], 20 if args.smoke else 2000,
                                    args.repeats)
            prof = step_profile(scenario, cosim)
            lc = libcosim_vs_ours(scenario, Path(folder))
            sweep = sweepbench.measure(Path(folder), args.fmus, args.smoke, repeats=1 if args.smoke else args.repeats)
            nat = None if natives is None else {
                "do_step": native.do_step_costs(args.fmus, 200 if args.smoke else 20000, args.repeats),
                "profile": {f: call_profile(s, cosim[f"{f}_py_loop"][0], 200 if args.smoke else 20000)
                            for f, s in natives.items()}}
            plant = (physics.do_step_costs(args.fmus, 50 if args.smoke else 2000, args.repeats),
                     physics.real_time_factors(args.fmus, Path(folder), 0.6 if args.smoke else None))
        except (CheckFailed, sweepbench.RowsDiffer) as failure:
            print(f"bench: check failed: {failure}", file=sys.stderr)
            return 1
    text = report(args, info, cosim, scale, prof, lc, sweep, nat, plant)
    print(text, end="")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
