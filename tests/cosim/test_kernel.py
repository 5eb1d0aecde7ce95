"""The C stepping kernel (cosim.kernel) gives the Python loop's runs bit for bit: every
shipped scenario, native FMI 2 and FMI 3, every coupling semantics; a refusal mid-stretch
keeps the same rows and message; Python FMUs stay in the Python loop."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from obbcpg.cosim import kernel
from obbcpg.cosim.coupling import COUPLINGS
from obbcpg.cosim.master import CoSimulationError, Master
from obbcpg.cosim.scenario import load_scenario

from conftest import BUILT, SCENARIOS  # noqa: E402
from test_master import FAILING as FAILING_AT_30  # noqa: E402

NAMES = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
SEMANTICS = [(c.algorithm, c.initial_exchange) for c in COUPLINGS]


def _run(scenario, algorithm, initial_exchange, kernel_on, progress=None):
    """(result or the CoSimulationError's partial result, whether the kernel stepped it)."""
    with Master(scenario, algorithm, initial_exchange, log=None, progress=progress, kernel=kernel_on) as master:
        try:
            result = master.run()
        except CoSimulationError as failure:
            result = failure.result
        return result, isinstance(master.stepper, kernel.Stepper)


@pytest.fixture(scope="module")
def compiled(native_build):
    assert kernel.library() is not None, "the kernel did not compile"


def test_a_kernel_that_does_not_compile_leaves_no_file_and_the_master_its_python_loop(tmp_path, monkeypatch):
    target = tmp_path / "kernel" / "obbcpg_kernel-x.so"
    monkeypatch.setattr(kernel, "FLAGS", kernel.FLAGS + ("-fno-such-option",))
    assert kernel._compile(target) is False
    assert list(target.parent.iterdir()) == []  # the compiler's temporary output removed
    monkeypatch.setattr(kernel, "FLAGS", kernel.FLAGS[:-1])
    monkeypatch.setattr("obbcpg.fmi.native.build.compiler", lambda: None)
    assert kernel._compile(target) is False and not target.exists()
    monkeypatch.undo()
    assert kernel._compile(target) is True and target.is_file()


@pytest.mark.parametrize("flavour", ["native-fmi2", "native-fmi3"])
@pytest.mark.parametrize("name", NAMES)
def test_the_kernel_gives_the_python_loops_trace_bit_for_bit(compiled, tmp_path, name, flavour):
    scenario = load_scenario(SCENARIOS / f"{name}.toml", fmus=flavour)
    for algorithm, initial_exchange in SEMANTICS:
        python, used = _run(scenario, algorithm, initial_exchange, False)
        assert not used
        fast, used = _run(scenario, algorithm, initial_exchange, None)  # the default: the kernel when it can
        assert used and fast.complete and python.complete
        assert fast.rows == python.rows == scenario.rows and fast.names == python.names
        assert np.array_equal(fast.values, python.values), (algorithm, initial_exchange)
        a, b = fast.write_csv(tmp_path / "kernel.csv"), python.write_csv(tmp_path / "python.csv")
        assert a.read_bytes() == b.read_bytes()


#: test_master's refused run, shortened: r_extensor = 1 - 1 = 0 commanded at 6 s.
FAILING = FAILING_AT_30.replace("stop = 40.0", "stop = 8.0").replace("time = 30.0", "time = 6.0")


@pytest.mark.parametrize("flavour", ["native-fmi2", "native-fmi3"])
def test_a_refused_step_mid_stretch_keeps_the_python_loops_rows_and_message(compiled, tmp_path, flavour):
    path = tmp_path / "failing.toml"
    path.write_text(FAILING.replace("../build/", f"{BUILT}/"))
    scenario = load_scenario(path, fmus=flavour)
    for algorithm, initial_exchange in SEMANTICS:
        python, _ = _run(scenario, algorithm, initial_exchange, False)
        fast, used = _run(scenario, algorithm, initial_exchange, True)
        assert used
        # The command is in force from update 61 (t = 6.1 s): the step from 6.09 s is refused.
        prefix = "fmi2DoStep" if flavour == "native-fmi2" else "fmi3DoStep"
        assert fast.error == python.error and fast.error.startswith(f"cpg: {prefix} in the step from t = 6.09 s "
                                                                    f"returned discard: ")
        assert "effective r_extensor = 0" in fast.error
        assert fast.rows == python.rows == 610
        assert np.array_equal(fast.values[:fast.rows], python.values[:python.rows])


def test_ctrl_c_during_a_stretch_stops_the_run_at_the_next_stretch_with_the_rows_kept(compiled):
    scenario = load_scenario(SCENARIOS / "hexapod_tripod.toml", fmus="native-fmi2")
    seen = []

    def progress(fraction):
        if not seen:
            os.kill(os.getpid(), signal.SIGINT)  # noted by the master, raised between stretches
        seen.append(fraction)

    with Master(scenario, log=None, progress=progress) as master:
        with pytest.raises(KeyboardInterrupt):
            master.run()
        assert isinstance(master.stepper, kernel.Stepper)
        # Stopped at the first progress point (1 % of the steps), that row recorded.
        assert len(seen) == 1 and master.result.rows == scenario.steps // 100 + 1


def test_python_fmus_stay_in_the_python_loop(compiled, fmus):
    scenario = load_scenario(SCENARIOS / "paper_fig2a.toml", fmus="python")
    result, used = _run(scenario, None, None, None)
    assert result.complete and not used
    with Master(scenario, log=None, kernel=True) as master:
        with pytest.raises(ValueError, match="the C kernel cannot step this run"):
            master.run()
