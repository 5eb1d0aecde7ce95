"""The transition rule (eq. 3) is one function in Python (`core.transition.in_force`) and one in
C (`cpg_model_in_force`, fmu_src/_shared/cpg_model.h): on a grid of r, s, dr up to the Integer
limits, the native FMUs put the Python value in force (r_X_eff) or refuse the step naming it."""

from __future__ import annotations

import itertools

import pytest

from obbcpg.core.transition import in_force, signal_names

INT32_MIN, INT32_MAX = -2**31, 2**31 - 1
R = (1, 2, INT32_MAX)  #: start values of r_X
DR = (INT32_MIN, INT32_MIN + 1, -8, -2, -1, 0, 1, 5, INT32_MAX - 1, INT32_MAX)


def in_force_by_c(fmu, group: str, r: int, folder) -> dict[tuple[bool, int], int | str]:
    """(s, dr) -> r_<group>_eff after one update of the native FMI 2 `fmu` started with
    r_<group> = r, or the refusal's message."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    messages = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, message: messages.append(message.decode()))
    callbacks.allocateMemory, callbacks.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
    slave = FMU2Slave(guid=fmu.token, unzipDirectory=extract(str(fmu.path), unzipdir=str(folder)),
                      modelIdentifier=fmu.name, instanceName="cpg")
    slave.instantiate(callbacks=callbacks)
    s_name, dr_name = signal_names(group)
    seen, t = {}, 0.0
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.setInteger([fmu.variable(f"r_{group}")], [r])
        slave.exitInitializationMode()
        period = slave.getReal([fmu.variable("update_period")])[0]
        for s, dr in itertools.product((False, True), DR):
            slave.setBoolean([fmu.variable(s_name)], [s])
            slave.setInteger([fmu.variable(dr_name)], [dr])
            try:
                slave.doStep(t, period)
            except FMICallException:
                seen[s, dr] = messages[-1]
                continue
            t += period
            seen[s, dr] = slave.getInteger([fmu.variable(f"r_{group}_eff")])[0]
    finally:
        slave.freeInstance()
    return seen


#: (FMU, group, r at the start): HexapodCpg's preset refuses a start r_extensor of INT32_MAX.
CASES = [("ObbCpg", g, r) for g in ("i", "j") for r in R] + [("HexapodCpg", "extensor", r) for r in R[:2]]


@pytest.mark.parametrize("name, group, r", CASES)
def test_python_and_c_put_the_same_reversibility_in_force(native, tmp_path, name, group, r):
    seen = in_force_by_c(native[name, 2], group, r, tmp_path)
    for (s, dr), got in seen.items():
        value = in_force(r, s, dr)
        if 1 <= value <= INT32_MAX:
            assert got == value, (s, dr)
        else:
            assert f"effective r_{group} = {value} at t = " in got, (s, dr, got)
    assert {in_force(r, True, dr) for dr in DR} & {0, INT32_MAX + 1}  # the grid meets both limits
