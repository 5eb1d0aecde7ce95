"""Native against Python FMUs: doStep cost per FMU, and the whole hexapod_transitions run.

    .venv/bin/python bench/native.py [--repeat N] [--out FILE]

1. doStep cost of each FMU (ObbCpg, HexapodCpg, QuadrupedCpg, LegDynamics), Python flavour
   (build/<Name>.fmu) against native FMI 2 and FMI 3 (build/native/fmi{2,3}/<Name>.fmu):
   the binary's own doStep called through ctypes with the scenarios' step h = 0.01 s
   (a CPG update every tenth step at update_period 0.1 s; ten 1 ms internal steps of the legs).
2. hexapod_transitions with our master on Python FMUs, on native FMI 2 and on native FMI 3
   FMUs, and fmpy's simulate_ssp on the same native FMI 2 FMUs (Jacobi, as fmpy runs it);
   ratios from one run of each (interleaved, medians over --repeat).
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent

from obbcpg.cosim.scenario import load_scenario  # noqa: E402
from obbcpg.cosim.ssp import export_ssp, simulate_exported  # noqa: E402
from obbcpg.fmi.native.build import build_native, native_fmu  # noqa: E402

NAMES = ("ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics")
SCENARIO = REPO / "scenarios" / "hexapod_transitions.toml"
H = 0.01


def _open(path: Path, version: int, folder: Path):
    from fmpy import extract, read_model_description

    md = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(folder))
    if version == 2:
        from fmpy.fmi2 import FMU2Slave

        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="bench")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
    else:
        from fmpy.fmi3 import FMU3Slave

        slave = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        slave.instantiate()
        slave.enterInitializationMode(startTime=0.0)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return slave, vrs


def do_step_cost(path: Path, version: int, name: str, steps: int) -> float:
    """Microseconds per doStep of the binary, h = 0.01 s."""
    with tempfile.TemporaryDirectory() as folder:
        slave, vrs = _open(path, version, Path(folder))
        if name in ("HexapodCpg", "QuadrupedCpg"):
            (slave.setReal if version == 2 else slave.setFloat64)([vrs["update_period"]], [0.1])
        if name == "ObbCpg":
            (slave.setReal if version == 2 else slave.setFloat64)([vrs["update_period"]], [0.1])
        slave.exitInitializationMode()
        if name == "LegDynamics":
            (slave.setReal if version == 2 else slave.setFloat64)([vrs["flexor_L1"], vrs["extensor_R1"]], [1.0, 1.0])
        component = slave.component
        if version == 2:
            step = slave.dll.fmi2DoStep
            call = lambda t: step(component, t, H, 1)  # noqa: E731
        else:
            step = slave.dll.fmi3DoStep
            flags = [ctypes.c_bool() for _ in range(3)] + [ctypes.c_double()]
            refs = [ctypes.byref(f) for f in flags]
            call = lambda t: step(component, t, H, 1, *refs)  # noqa: E731
        begin = time.perf_counter()
        for k in range(steps):
            if call(k * H) > 1:
                raise RuntimeError(f"{path}: doStep failed at step {k}")
        elapsed = time.perf_counter() - begin
        slave.terminate()
        slave.freeInstance()
    return elapsed / steps * 1e6


def transitions(flavour: str) -> float:
    """Seconds of one whole hexapod_transitions run (FMUs loaded and freed included), in a fresh
    process: pythonfmu FMUs do not load again into a process that has freed them."""
    import subprocess

    script = ("import time,sys;from obbcpg.cosim.master import Master;from obbcpg.cosim.scenario import load_scenario;"
              f"s=load_scenario({str(SCENARIO)!r},fmus={flavour!r});b=time.perf_counter();"
              "m=Master(s,log=None).__enter__();m.run();m.close();print(time.perf_counter()-b)")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return float(done.stdout.split()[-1])


def transitions_ssp(folder: Path) -> float:
    scenario = load_scenario(SCENARIO, fmus="native-fmi2")
    ssp = export_ssp(scenario, folder / "native.ssp")
    begin = time.perf_counter()
    simulate_exported(scenario, ssp)
    return time.perf_counter() - begin


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--steps", type=int, default=20000, help="doSteps timed per FMU and flavour")
    parser.add_argument("--out", type=Path, help="write the markdown tables here too")
    args = parser.parse_args(argv)
    build_native()
    lines = ["## Native against Python FMUs", "",
             f"doStep cost, h = {H} s, microseconds per call (median of {args.repeat}; "
             f"{args.steps} steps each):", "",
             "| FMU | Python | native FMI 2 | native FMI 3 | speed-up (FMI 2) |", "|---|---|---|---|---|"]
    for name in NAMES:
        python = REPO / "build" / f"{name}.fmu"
        flavours = [(python, 2, max(args.steps // 20, 200)), (native_fmu(name, 2), 2, args.steps),
                    (native_fmu(name, 3), 3, args.steps)]
        costs = [[], [], []]
        for _ in range(args.repeat):
            for i, (path, version, steps) in enumerate(flavours):
                costs[i].append(do_step_cost(path, version, name, steps))
        py, n2, n3 = (statistics.median(c) for c in costs)
        lines.append(f"| {name} | {py:.2f} | {n2:.3f} | {n3:.3f} | {py / n2:.0f}x |")
    runs = {"python": [], "native-fmi2": [], "native-fmi3": [], "ssp": []}
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(args.repeat):
            for flavour in ("python", "native-fmi2", "native-fmi3"):
                runs[flavour].append(transitions(flavour))
            runs["ssp"].append(transitions_ssp(Path(folder)))
    t = {k: statistics.median(v) for k, v in runs.items()}
    lines += ["", f"hexapod_transitions (60 s, 6000 steps), whole run in seconds (median of {args.repeat}):", "",
              "| run | s | ratio |", "|---|---|---|",
              f"| our master, Python FMUs | {t['python']:.3f} | 1 |",
              f"| our master, native FMI 2 | {t['native-fmi2']:.3f} | {t['python'] / t['native-fmi2']:.1f}x faster |",
              f"| our master, native FMI 3 | {t['native-fmi3']:.3f} | {t['python'] / t['native-fmi3']:.1f}x faster |",
              f"| fmpy simulate_ssp, native FMI 2 | {t['ssp']:.3f} | ours {t['ssp'] / t['native-fmi2']:.1f}x faster |"]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
