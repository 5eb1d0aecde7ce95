"""Scheduling by multiple edge reversal (SMER): the integer graph dynamics of Section II.A.

Each edge a-b holds integer resources, some on a's side, the rest on b's. A node
operates (is a sink) iff it holds at least its reversibility r on every one of its
edges; operating, it hands r back across each edge. All sinks of a step operate at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .exact import check_reversibilities
from .topology import Topology


def check_edge(name: str, r_a: int, r_b: int, held_a: int, held_b: int) -> None:
    """Raise ValueError naming the edge, the rule and the numbers if rules (1) or (2) fail.

    Rule (1): max(r_a, r_b) <= e <= r_a + r_b - 1, with e = held_a + held_b.
    Rule (2): the greatest multiples of gcd(r_a, r_b) not above each side's count add
    up to f = r_a + r_b - gcd (no deadlock, no starvation).
    """
    for side, held in (("a", held_a), ("b", held_b)):
        if isinstance(held, bool) or not isinstance(held, int) or held < 0:
            raise ValueError(f"edge {name}: resources held = {held!r}: must be a whole number >= 0")
    e = held_a + held_b
    low, high = max(r_a, r_b), r_a + r_b - 1
    if not low <= e <= high:
        raise ValueError(
            f"edge {name} breaks rule (1): e = {e} resources, needs {low} <= e <= {high} "
            f"(max(r) <= e <= r_a + r_b - 1 with r = {r_a}, {r_b})"
        )
    g = math.gcd(r_a, r_b)
    f = r_a + r_b - g
    usable = held_a // g * g + held_b // g * g
    if usable != f:
        raise ValueError(
            f"edge {name} breaks rule (2): held {held_a} + {held_b} gives {usable} usable in multiples "
            f"of gcd = {g}, needs f = r_a + r_b - gcd = {f} (r = {r_a}, {r_b})"
        )


@dataclass
class Smer:
    """A SMER configuration: reversibilities per node and (held by a, held by b) per edge."""

    topology: Topology
    r: tuple[int, ...]
    held: list[list[int]]

    def __init__(self, topology: Topology, reversibilities: Sequence[int], held: Sequence[Sequence[int]]):
        self.topology = topology
        self.r = check_reversibilities(topology, reversibilities)
        if len(held) != len(topology.edges):
            raise ValueError(f"resources: {len(held)} pairs given for {len(topology.edges)} edges")
        self.held = [list(pair) for pair in held]
        for e, ((a, b), (h_a, h_b)) in enumerate(zip(topology.edges, self.held)):
            check_edge(topology.edge_name(e), self.r[a], self.r[b], h_a, h_b)

    def sinks(self) -> frozenset[int]:
        """Nodes holding at least their reversibility on every edge: those that operate now."""
        ok = [True] * len(self.topology.neurons)
        for (a, b), (h_a, h_b) in zip(self.topology.edges, self.held):
            ok[a] &= h_a >= self.r[a]
            ok[b] &= h_b >= self.r[b]
        return frozenset(i for i, yes in enumerate(ok) if yes)

    def step(self) -> frozenset[int]:
        """Operate every sink once; return the set that operated."""
        operating = self.sinks()
        if not operating:
            raise RuntimeError("SMER deadlock: no node holds enough resources on all its edges")
        for (a, b), pair in zip(self.topology.edges, self.held):
            give = self.r[a] * (a in operating) - self.r[b] * (b in operating)
            pair[0] -= give
            pair[1] += give
        return operating

    def state(self) -> tuple[int, ...]:
        """The orientation: resources on each edge's a side."""
        return tuple(h_a for h_a, _ in self.held)

    def cycle(self, max_steps: int = 1_000_000) -> tuple[int, list[frozenset[int]]]:
        """Step until an orientation repeats; return (transient length, sink sets of one period)."""
        seen: dict[tuple[int, ...], int] = {}
        history: list[frozenset[int]] = []
        for step in range(max_steps):
            state = self.state()
            if state in seen:
                return seen[state], history[seen[state]:]
            seen[state] = step
            history.append(self.step())
        raise RuntimeError(f"SMER: no period within {max_steps} steps")
