"""The reference arithmetic: an OBB network in exact rationals (paper eq. 1-3).

Plain loops over `fractions.Fraction`, written to be read against the equations:
per edge e = (a, b), one update is
    M_a(k) = M_a(k-1) + (-r_a v_a(k-1) + r_b v_b(k-1)) / r'
    M_b(k) = M_b(k-1) + ( r_a v_a(k-1) - r_b v_b(k-1)) / r'
and a neuron fires, v(k) = 1, iff M(k) - theta > 0 on every one of its edges.
Start values are read as decimals (0.66 is 66/100).
"""

from __future__ import annotations

import warnings
from fractions import Fraction
from typing import Sequence

from .params import EdgeParams, check_reversibility, decimal_fraction
from .topology import Topology


def check_potentials(topology: Topology, potentials: Sequence[Sequence[object]]) -> list[list[Fraction]]:
    """Exact start potentials, one (M_a, M_b) pair per edge; warn where a pair does not sum to 1."""
    if len(potentials) != len(topology.edges):
        raise ValueError(f"potentials: {len(potentials)} pairs given for {len(topology.edges)} edges")
    exact = []
    for e, pair in enumerate(potentials):
        a, b = topology.edges[e]
        names = (f"M_{topology.neurons[a]}_start", f"M_{topology.neurons[b]}_start")
        if len(pair) != 2:
            raise ValueError(f"potentials of edge {topology.edge_name(e)}: {pair!r} is not a pair")
        m = [decimal_fraction(name, value) for name, value in zip(names, pair)]
        total = m[0] + m[1]
        if total != 1:
            kind = "dead zone (both may stay silent)" if total < 1 else "co-firing (both may fire)"
            warnings.warn(
                f"edge {topology.edge_name(e)}: start potentials sum to {float(total):g}, not 1: {kind}",
                stacklevel=3,
            )
        exact.append(m)
    return exact


def check_reversibilities(topology: Topology, reversibilities: Sequence[object]) -> tuple[int, ...]:
    """One whole reversibility >= 1 per neuron, or ValueError naming the neuron."""
    if len(reversibilities) != len(topology.neurons):
        raise ValueError(f"reversibilities: {len(reversibilities)} given for {len(topology.neurons)} neurons")
    return tuple(check_reversibility(f"r_{n}", r) for n, r in zip(topology.neurons, reversibilities))


class ExactCpg:
    """An OBB network stepped in exact rational arithmetic: the reference."""

    def __init__(self, topology: Topology, reversibilities: Sequence[int], potentials: Sequence[Sequence[object]]):
        self.topology = topology
        self.M = check_potentials(topology, potentials)
        self.r = check_reversibilities(topology, reversibilities)
        self.params = [EdgeParams.derive(self.r[a], self.r[b]) for a, b in topology.edges]
        self.k = 0
        self.v = self._fire()

    def _fire(self) -> tuple[bool, ...]:
        fires = [True] * len(self.topology.neurons)
        for (a, b), p, m in zip(self.topology.edges, self.params, self.M):
            if not m[0] - p.theta_a > 0:
                fires[a] = False
            if not m[1] - p.theta_b > 0:
                fires[b] = False
        return tuple(fires)

    def step(self, reversibilities: Sequence[int] | None = None) -> tuple[bool, ...]:
        """Advance one update; new reversibilities (if given) set the thresholds of this update
        and the weights of the next (docs/model.md)."""
        v = self.v
        for (a, b), p, m in zip(self.topology.edges, self.params, self.M):
            if v[a] or v[b]:
                delta = Fraction(-p.r_a * v[a] + p.r_b * v[b], p.r_prime)
                m[0] += delta
                m[1] -= delta
        if reversibilities is not None:
            self.r = check_reversibilities(self.topology, reversibilities)
            self.params = [EdgeParams.derive(self.r[a], self.r[b]) for a, b in self.topology.edges]
        self.k += 1
        self.v = self._fire()
        return self.v
