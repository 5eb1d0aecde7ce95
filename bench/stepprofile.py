"""Where the time of one co-simulation step goes: manual timers around every FMI call.

Runs a scenario with `obbcpg.cosim.master.Master`'s own plan (`cosim.plan`: its value-reference arrays,
buffers and batched calls) in a copy of its Jacobi loop that reads `time.perf_counter`
around each doStep, get and set. The master's own work is what an untimed run costs
beyond the FMI calls: (untimed run) - (sum of the timed calls). The model cores' share
of each doStep comes from the monolithic loop with timers (`monolithic.run(timers=True)`).
"""

from __future__ import annotations

import time
from collections import defaultdict

from obbcpg.cosim.master import Master
from obbcpg.cosim.plan import make_plan
from obbcpg.cosim.system import Scenario

_KIND = {f"fmi{v}{d}{t}": f"{d.lower()}{k}" for v, types in ((2, ("Real", "Integer", "Boolean")),
                                                             (3, ("Float64", "Int32", "Boolean")))
         for d in ("Get", "Set") for t, k in zip(types, ("Real", "Integer", "Boolean"))}


def timed_calls(scenario: Scenario) -> dict[str, float]:
    """Total wall time (s) per `instance FMI-call` over a Jacobi run without initial exchange
    (the stepping loop only; nothing is recorded)."""
    totals: dict[str, float] = defaultdict(float)
    clock = time.perf_counter
    with Master(scenario, "jacobi", False, log=None) as master:
        plan = make_plan(scenario, master.slaves, master.coupling)
        sets = [(f"{slave.name} {_KIND[x.fn.__name__]}", x)
                for slave in master.slaves.values() for x in slave.sets]
        slaves = [(slave, f"{slave.name} doStep", [(f"{slave.name} {_KIND[x.fn.__name__]}", x) for x in slave.gets])
                  for slave in master.slaves.values()]
        start, h = scenario.start, scenario.step
        for n in range(scenario.steps):
            if n in plan.changes:
                master._apply(plan, n)
            t = start + n * h
            if n > 0:  # no initial exchange: the first step runs on the start values
                for key, put in sets:
                    t0 = clock()
                    if put.gather is not None:
                        put.gather.out[:] = put.gather.store[put.gather.index]
                    values = bytes(put.buffer)
                    if values != put.last:  # as the master does: set only a change
                        status = put.fn(*put.args)
                        assert status <= 1, (key, status)
                        put.last = values
                    totals[key] += clock() - t0
            for slave, key, gets in slaves:
                t0 = clock()
                status = slave.do_step(t, h)
                totals[key] += clock() - t0
                assert status <= 1, (key, status)
                for key, get in gets:
                    t0 = clock()
                    status = get.fn(*get.args)
                    totals[key] += clock() - t0
                    assert status <= 1, (key, status)
    # What the timing itself adds to each call (two clock reads and a sum), taken off.
    overhead = _timer_overhead(totals)
    return {key: total - overhead * scenario.steps for key, total in totals.items()}


def _timer_overhead(totals: dict[str, float], rounds: int = 20000) -> float:
    clock = time.perf_counter
    key = next(iter(totals))
    scratch = defaultdict(float, {key: 0.0})
    t0 = clock()
    for _ in range(rounds):
        t1 = clock()
        scratch[key] += clock() - t1
    return (clock() - t0) / rounds - _empty_loop(rounds)


def _empty_loop(rounds: int) -> float:
    clock = time.perf_counter
    t0 = clock()
    for _ in range(rounds):
        pass
    return (clock() - t0) / rounds


def empty_call(scenario: Scenario, instance: str, calls: int) -> float:
    """Seconds per fmi2GetReal (fmi3GetFloat64) of no variable on `instance`: what any FMI call
    costs before it moves a value (ctypes, then for the Python flavour pythonfmu's C++ and Python
    layers), median of 5 batches."""
    import ctypes
    import statistics

    clock = time.perf_counter
    with Master(scenario, "jacobi", False, log=None) as master:
        slave = master.slaves[instance]
        get, args = slave.adapter.value_call("get", "Real", (ctypes.c_uint * 1)(), 0, (ctypes.c_double * 1)())
        batches = []
        for _ in range(5):
            t0 = clock()
            for _ in range(calls):
                get(*args)
            batches.append((clock() - t0) / calls)
    return statistics.median(batches)
