"""The neural network next to the integer SMER engine it comes from (paper Section II.A-B).

On an edge a-b the neural potentials and SMER resource counts correspond through

    held_a = (M_a - theta_a) * r' + r_a - 1/2,     held_b = (M_b - theta_b) * r' + r_b - 1/2,

with held_a + held_b = r_a + r_b - 1 when M_a + M_b = 1 (`network.held_to_potentials` is
the inverse). While every count is a whole number in 0..r_a + r_b - 1 the neural network
*is* that SMER graph: same sinks, same hand-overs. Potentials off this lattice (a
decimal start like Table 1's 0.66, or the state a transition leaves behind) have no SMER
counterpart; see docs/network.md for where and why the two then part.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

from ..core.exact import ExactCpg
from ..core.network import held_to_potentials
from ..core.params import EdgeParams
from ..core.smer import Smer
from ..core.topology import Topology


def potentials_to_held(
    topology: Topology, reversibilities: Sequence[int], potentials: Sequence[Sequence[Fraction]]
) -> list[tuple[Fraction, Fraction]]:
    """The SMER counts (held by a, held by b) per edge that the exact potentials stand for."""
    out = []
    for (a, b), (m_a, m_b) in zip(topology.edges, potentials):
        p = EdgeParams.derive(reversibilities[a], reversibilities[b])
        half = Fraction(1, 2)
        out.append(((Fraction(m_a) - p.theta_a) * p.r_prime + p.r_a - half,
                    (Fraction(m_b) - p.theta_b) * p.r_prime + p.r_b - half))
    return out


def off_lattice(
    topology: Topology, reversibilities: Sequence[int], potentials: Sequence[Sequence[Fraction]]
) -> list[tuple[str, Fraction, Fraction]]:
    """Edges whose counts are not whole numbers in 0..r_a + r_b - 1: (edge name, held_a, held_b)."""
    bad = []
    for e, ((a, b), (h_a, h_b)) in enumerate(zip(topology.edges, potentials_to_held(topology, reversibilities, potentials))):
        total = reversibilities[a] + reversibilities[b] - 1
        if any(h.denominator != 1 or not 0 <= h <= total for h in (h_a, h_b)):
            bad.append((topology.edge_name(e), h_a, h_b))
    return bad


@dataclass(frozen=True)
class Comparison:
    """Neural firing sets and SMER sink sets, update by update, from the same start."""

    neural: list[frozenset[int]]
    smer: list[frozenset[int]]

    @property
    def first_difference(self) -> int | None:
        """The first update at which the two differ, or None if they agree throughout."""
        return next((k for k, (n, s) in enumerate(zip(self.neural, self.smer)) if n != s), None)


def compare(
    topology: Topology, reversibilities: Sequence[int], held: Sequence[Sequence[int]], updates: int
) -> Comparison:
    """Run the SMER engine from `held` and the exact neural network from the potentials the
    counts give (`network.held_to_potentials`), for updates 0..`updates`."""
    smer = Smer(topology, reversibilities, held)
    potentials = [held_to_potentials(reversibilities[a], reversibilities[b], h_a)
                  for (a, b), (h_a, _) in zip(topology.edges, held)]
    cpg = ExactCpg(topology, reversibilities, potentials)
    neural, sinks = [], []
    for k in range(updates + 1):
        if k:
            cpg.step()
        neural.append(frozenset(i for i, fires in enumerate(cpg.v) if fires))
        sinks.append(smer.step())
    return Comparison(neural, sinks)
