"""The master's parts on their own: the coupling table (cosim.coupling), the log sink of FMI 2
and FMI 3 (cosim.callbacks), the signal deferral (cosim.interrupts)."""

from __future__ import annotations

import os
import signal

import pytest

from obbcpg.conformance import crosscheck
from obbcpg.cosim import scenario as scenario_module
from obbcpg.cosim.callbacks import MessageLog, fmi3_logger, status_name
from obbcpg.cosim.coupling import ALGORITHMS, COUPLINGS, coupling_of
from obbcpg.cosim.interrupts import Deferred, SigtermAsInterrupt


def test_every_coupling_is_one_entry_that_the_reader_and_the_checker_use():
    assert [c.tag for c in COUPLINGS] == ["gauss_seidel", "jacobi", "jacobi_noinit"]
    assert ALGORITHMS == ("gauss-seidel", "jacobi") == scenario_module.ALGORITHMS
    assert crosscheck.SEMANTICS is COUPLINGS
    for c in COUPLINGS:
        assert coupling_of(c.algorithm, c.initial_exchange) is c
    assert coupling_of("gauss-seidel", False) is COUPLINGS[0]  # no initial exchange to choose
    with pytest.raises(ValueError, match="algorithm = 'newton': must be one of gauss-seidel, jacobi"):
        coupling_of("newton", True)


def test_the_phases_and_source_points_of_each_coupling():
    seidel, jacobi, noinit = COUPLINGS
    assert seidel.phases(["cpg", "legs"]) == [["cpg"], ["legs"]]
    assert jacobi.phases(["cpg", "legs"]) == noinit.phases(["cpg", "legs"]) == [["cpg", "legs"]]
    assert [seidel.source_point(n) for n in range(3)] == [1, 2, 3]  # the outputs just produced
    assert [jacobi.source_point(n) for n in range(3)] == [0, 1, 2]  # those of the step's start
    assert [noinit.source_point(n) for n in range(3)] == [None, 1, 2]  # the start values first
    assert seidel.initial_exchange and jacobi.initial_exchange and not noinit.initial_exchange


def test_a_message_log_keeps_every_message_and_survives_a_failing_sink():
    seen = []

    def failing(*message):
        seen.append(message)
        raise RuntimeError("sink broken")

    log = MessageLog(failing)
    fmi3_logger(log, "cpg")(None, 2, b"logStatusDiscard", b"h = 0 refused")
    fmi3_logger(log, "cpg")(None, 9, None, None)
    assert seen[0] == ("cpg", "discard", "logStatusDiscard", "h = 0 refused")
    assert log.messages == [("cpg", "discard", "h = 0 refused"), ("cpg", "9", "")]
    assert status_name(4) == "fatal" and status_name(-1) == "-1"
    fmi3_logger(None, "cpg")(None, 0, b"", b"nobody listens")  # no sink: nothing happens


def test_signals_inside_a_deferral_are_noted_and_raised_at_a_check():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with Deferred() as deferred:
        deferred.check()  # nothing noted yet
        os.kill(os.getpid(), signal.SIGTERM)
        assert deferred.noted
        with pytest.raises(KeyboardInterrupt):
            deferred.check()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    with deferred:
        assert not deferred.noted  # each stretch starts afresh


def test_sigterm_is_ctrl_c_until_restored():
    before = signal.getsignal(signal.SIGTERM)
    sigterm = SigtermAsInterrupt()
    sigterm.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
            signal.pthread_sigmask(signal.SIG_BLOCK, [])  # a call that lets the handler run
    finally:
        sigterm.restore()
    sigterm.restore()  # again: nothing
    assert signal.getsignal(signal.SIGTERM) == before
