"""N instantiate/free cycles of one FMU through fmpy, then (optionally) a scenario checked in
the same process; prints JSON with the resident memory (KiB) around the cycles.
usage: python fmpy_cycles.py FMU [N=1000] [WARMUP=50] [SCENARIO]"""
import json
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def rss_kib():
    return int(next(line for line in open("/proc/self/status") if line.startswith("VmRSS")).split()[1])


fmu = sys.argv[1]
n = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
warm = int(sys.argv[3]) if len(sys.argv) > 3 else 50
md = read_model_description(fmu)
folder = extract(fmu)


def cycle():
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="c")
    s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
    s.doStep(0.0, 1.0); s.terminate(); s.freeInstance()


for _ in range(warm):
    cycle()
before = rss_kib()
for _ in range(n):
    cycle()
after = rss_kib()
shutil.rmtree(folder)
checked = None
if len(sys.argv) > 4:  # the FMU's module globals must have survived the cycles: a real run after them
    from obbcpg.cli import main
    checked = main(["check", sys.argv[4]])
print(json.dumps({"before": before, "after": after, "kib_per_cycle": (after - before) / max(n, 1), "check": checked}))
