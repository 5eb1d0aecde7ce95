"""Generated CPG networks of N legs for the scaling benchmark (paper Section III.C, scaled up).

Each leg is a flexor F_i and an extensor E_i on one OBB edge; the flexors are glued on a
ring F_0 - F_1 - ... - F_{N-1} - F_0 (the quadruped's layout, models/quadruped.toml, for
any even N). Start potentials come the documented way (docs/network.md): SMER resources
per edge turned into potentials by `network.held_to_potentials`. The graph is
two-coloured (A = even flexors and odd extensors, B = the rest) and every edge starts
oriented toward its A end with `network.toward`, an acyclic orientation: A fires, the
edges reverse, B fires, and so on (a tripod-like period of 2 updates), never a deadlock.
"""

from __future__ import annotations

from obbcpg.core.network import held_to_potentials, toward
from obbcpg.core.topology import Topology


def ring_network(legs: int, r_flexor: int = 1, r_extensor: int = 1):
    """(topology, reversibilities, potentials) of `legs` legs (even, >= 4) on a flexor ring."""
    if legs < 4 or legs % 2:
        raise ValueError(f"legs = {legs}: the flexor ring needs an even number of legs >= 4")
    names = [f"F_{i}" for i in range(legs)] + [f"E_{i}" for i in range(legs)]
    pairs = [(f"F_{i}", f"E_{i}") for i in range(legs)] + [(f"F_{i}", f"F_{(i + 1) % legs}") for i in range(legs)]
    topology = Topology.from_names(names, pairs)
    r = tuple(r_flexor if n.startswith("F") else r_extensor for n in names)

    def colour_a(name: str) -> bool:
        return (int(name[2:]) % 2 == 0) == name.startswith("F")

    potentials = []
    for a, b in topology.edges:
        ra, rb = r[a], r[b]
        held_a = toward(ra, rb) if colour_a(names[a]) else ra + rb - 1 - toward(rb, ra)
        potentials.append(held_to_potentials(ra, rb, held_a))
    return topology, r, tuple(potentials)
