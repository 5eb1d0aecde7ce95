"""Every status an FMU can return from a step, through both stepping loops (cosim.loop in
Python, cosim.kernel in C) and both FMI versions: OK and Warning go on; a status outside the
standard's set (-1, 7) is an error, not OK; after Fatal the master calls nothing of that
instance again (FMI 2.0 and 3.0: no function, FreeInstance included)."""

from __future__ import annotations

import ctypes

import pytest

from obbcpg.cosim.master import CoSimulationError, Master
from obbcpg.cosim.scenario import load_scenario

from conftest import SCENARIOS  # noqa: E402

STEP2 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)
STEP3 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                         ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)


def _run_with_cpg_step_returning(status: int, flavour: str, kernel: bool):
    """Run hexapod_tripod with the cpg's doStep returning `status` from its third call on:
    (the CoSimulationError or None, the doSteps made, the cpg's terminate/free calls after it)."""
    scenario = load_scenario(SCENARIOS / "hexapod_tripod.toml", fmus=flavour)
    calls, after = [], []
    with Master(scenario, log=None, kernel=kernel) as master:
        slave = master.slaves["cpg"]
        adapter = slave.adapter
        kind = STEP3 if adapter.PREFIX == "fmi3" else STEP2
        real = kind(ctypes.cast(adapter.raw(slave.step_name), ctypes.c_void_p).value)  # typed: takes C's ints
        own = slave.do_step

        def step(*args):  # the kernel's call (instance, t, h, ...)
            calls.append(args[1])
            return real(*args) if len(calls) < 3 else status

        fake = kind(step)
        adapter.raw = lambda name, raw=adapter.raw: fake if name == slave.step_name else raw(name)
        slave.do_step = lambda t, h: (calls.append(t) or own(t, h)) if len(calls) < 2 else (calls.append(t) or status)
        for name in ("terminate", "free"):
            setattr(adapter, name, lambda name=name, real=getattr(adapter, name): after.append(name) or real())
        try:
            master.run()
            error = None
        except CoSimulationError as failure:
            error = failure
        uses_kernel = type(master.stepper).__name__ == "Stepper"
    assert uses_kernel == kernel
    return error, len(calls), after


CASES = [("native-fmi2", False), ("native-fmi2", True), ("native-fmi3", False), ("native-fmi3", True)]


@pytest.mark.parametrize("flavour, kernel", CASES)
@pytest.mark.parametrize("status", [-1, 7, -2**31])
def test_a_status_outside_the_standards_set_is_an_error(native_build, flavour, kernel, status):
    error, calls, after = _run_with_cpg_step_returning(status, flavour, kernel)
    assert calls == 3
    assert error is not None and error.result.rows == 3
    step = "fmi3DoStep" if flavour == "native-fmi3" else "fmi2DoStep"
    assert str(error).startswith(f"cpg: {step} in the step from t = 0.02 s returned {status} (not an FMI status)")
    assert after == ["free"]  # an error: freed, not terminated


@pytest.mark.parametrize("flavour, kernel", CASES)
def test_after_fatal_nothing_of_the_instance_is_called(native_build, flavour, kernel):
    error, calls, after = _run_with_cpg_step_returning(4, flavour, kernel)
    assert calls == 3 and "returned fatal" in str(error)
    assert after == []  # no terminate, no FreeInstance


@pytest.mark.parametrize("flavour, kernel", CASES[:2])
def test_warning_goes_on_and_discard_is_terminated_and_freed(native_build, flavour, kernel):
    error, calls, after = _run_with_cpg_step_returning(1, flavour, kernel)
    assert error is None and after == ["terminate", "free"]
    error, calls, after = _run_with_cpg_step_returning(2, flavour, kernel)
    assert "returned discard" in str(error) and after == ["terminate", "free"]
