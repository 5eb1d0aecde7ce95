"""A bare `fmpy simulate` of every FMU (no inputs, no start values: its DefaultExperiment),
each flavour and FMI version, shows what docs/fmus.md's default-experiment table says."""

from __future__ import annotations

import numpy as np
import pytest

from test_fmu_tables import FMUS_MD, tables

from obbcpg.core import topology
from obbcpg.core.simulate import simulate
from obbcpg.fmi.catalog import discover, network_of


def _network_cpg(name: str, result) -> None:
    """Every flexor and extensor is the exact network's of the first preset, at its r, update by update."""
    network = network_of(name)
    preset = network.preset(network.preset_names[0])
    updates = len(result) - 1
    trace = simulate(network.topology, network.reversibilities(preset.r_by_group), preset.potentials, updates,
                     exact=True)
    for leg in network.legs:
        assert list(result[f"flexor_{leg}"]) == list(trace.v[:, network.flexor[leg]].astype(float)), leg
        assert list(result[f"extensor_{leg}"]) == list(trace.v[:, network.extensor[leg]].astype(float)), leg
    assert set(result["r_flexor_eff"]) == {preset.r_by_group["flexor"]}
    assert set(result["r_extensor_eff"]) == {preset.r_by_group["extensor"]}


def _obb(name: str, result) -> None:
    """The OBB of Table 1: r = 3, 12 and M = 0.66, 0.34, exactly."""
    trace = simulate(topology.OBB, (3, 12), [(0.66, 0.34)], len(result) - 1, exact=True)
    assert list(result["v_i"]) == list(trace.v[:, 0].astype(float))
    assert list(result["v_j"]) == list(trace.v[:, 1].astype(float))
    assert set(result["r_i_eff"]) == {3} and set(result["r_j_eff"]) == {12}


def _legs_at_rest(name: str, result) -> None:
    """No command: every hip stays at its neutral angle, the body does not move."""
    for leg in ("L1", "L2", "L3", "R1", "R2", "R3"):
        assert np.all(result[f"angle_{leg}"] == 0.0), leg
    assert np.all(result["body_position"] == 0.0)


def _on_its_feet(name: str, result) -> None:
    """No command: the body never touches the floor; at the end it stands on all six feet."""
    assert np.all(result["body_contact"] == 0.0) and result["body_z"][-1] > 0.0
    assert all(result[f"contact_{leg}"][-1] == 1.0 for leg in ("L1", "L2", "L3", "R1", "R2", "R3"))


def _table(name: str, result) -> None:
    """Every output is its table's row in force at each row's time, through the last change."""
    d = discover()[name]
    assert result["time"][-1] >= d.table.times[-1] + 1.0
    for row in result:
        expected = d.table.rows[d.table.row_at(float(row["time"]), d.default_experiment[2])]
        assert tuple(row[v.name] for v in d.variables) == expected, row["time"]


#: What each row of the table says (its third column) and the check of it.
SHOWS = {
    "ObbCpg": ("60 updates of the OBB of Table 1 (`update_period` 1 s)", _obb),
    "HexapodCpg": ("200 updates of the wave gait (`update_period` 0.1 s)", _network_cpg),
    "QuadrupedCpg": ("200 updates of the walk", _network_cpg),
    "LegDynamics": ("the legs under no muscle command", _legs_at_rest),
    "MujocoHexapod": ("the body on its feet under no muscle command", _on_its_feet),
    "SignalTable": ("the table's changes, and a second after the last", _table),
}


def _documented() -> dict[str, str]:
    table = next(t for t in tables(FMUS_MD.read_text()) if t.header[:2] == ("FMU", "default experiment"))
    return {row[0].strip("`").removesuffix(".fmu"): row[2] for row in table.rows}


def test_every_fmu_s_bare_run_is_checked_as_the_docs_describe_it():
    assert {name: said for name, (said, _) in SHOWS.items()} == _documented()
    assert set(SHOWS) == set(discover())


@pytest.mark.parametrize("flavour", ["python", "native-fmi2", "native-fmi3"])
@pytest.mark.parametrize("name", sorted(SHOWS))
def test_a_bare_fmpy_simulate_shows_what_the_docs_say(fmus, request, name, flavour):
    from fmpy import simulate_fmu

    if flavour == "python":
        fmu = fmus[name]
    else:
        native = request.getfixturevalue("native")
        key = (name, int(flavour[-1]))
        if key not in native:
            pytest.skip(f"{name}'s native flavour was not built here")
        fmu = native[key].path
    start, stop, step = discover()[name].default_experiment
    result = simulate_fmu(str(fmu))
    assert result["time"][0] == start and len(result) == round((stop - start) / step) + 1
    SHOWS[name][1](name, result)
