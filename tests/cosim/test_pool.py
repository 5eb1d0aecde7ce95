"""Instances kept between runs (cosim.pool): runs on reset instances give the bits of runs on
fresh ones, for the Python flavour and native FMI 2 and FMI 3, also after a refused run."""

from __future__ import annotations

import numpy as np
import pytest

from obbcpg.cosim.master import CoSimulationError, run_scenario
from obbcpg.cosim.pool import InstancePool
from obbcpg.cosim.scenario import load_scenario
from obbcpg.sweep.spec import run_scenario_for

from conftest import BUILT, SCENARIOS  # noqa: E402

#: Runs of one base, changing parameters; the third is refused at its first step
#: (r_extensor = 0), so its instances are freed and the fourth gets new ones.
RUNS = [{"cpg.r_flexor": 5, "cpg.update_period": 0.1}, {"cpg.r_flexor": 2, "cpg.update_period": 0.05},
        {"cpg.r_extensor": 0}, {"cpg.r_flexor": 5, "cpg.update_period": 0.1}, {"cpg.gait": "tripod"}]


def _run(scenario, pool=None):
    try:
        return run_scenario(scenario, log=None, pool=pool)
    except CoSimulationError as failure:
        return failure.result


@pytest.mark.parametrize("flavour", ["python", "native-fmi2", "native-fmi3"])
def test_runs_on_reset_instances_equal_runs_on_fresh_ones(fmus, native_build, tmp_path, flavour):
    text = (SCENARIOS / "hexapod_wave.toml").read_text().replace("stop = 20.0", "stop = 1.0")
    path = tmp_path / "wave.toml"
    path.write_text(text.replace("../build/", f"{BUILT}/"))
    base = load_scenario(path, fmus=flavour)
    # The fresh runs first: pythonfmu keeps its logger per process, set by the latest instantiation.
    fresh_runs = [_run(run_scenario_for(base, values)) for values in RUNS]
    with InstancePool() as pool:
        kept = []
        for values, fresh in zip(RUNS, fresh_runs):
            reused = _run(run_scenario_for(base, values), pool)
            assert reused.error == fresh.error and reused.rows == fresh.rows
            assert np.array_equal(reused.values[:reused.rows], fresh.values[:fresh.rows]), values
            kept.append({id(f): f for adapters in pool.kept.values() for f in adapters})  # the objects held
        assert len(pool._extracted) == 2  # each FMU extracted and loaded once
        assert kept[0].keys() == kept[1].keys() and len(kept[0]) == 2  # the same two instances, reset
        # A refused run's instances are freed (one not yet taken when the CPG refuses to initialise stays).
        assert len(kept[2]) < 2 and kept[3].keys() != kept[0].keys()
        folder = pool.folder
    assert not folder.exists()
