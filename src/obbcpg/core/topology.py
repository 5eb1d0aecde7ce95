"""Who is coupled to whom: neurons and the OBB edges between them (docs/network.md).

A single OBB is the two-neuron topology `OBB`. A neuron with several edges is a
macroneuron: one clone per edge, firing iff every clone is above its threshold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable


@dataclass(frozen=True)
class Topology:
    """Neuron names and undirected edges given as (a, b) index pairs; a is the edge's 'i' side."""

    neurons: tuple[str, ...]
    edges: tuple[tuple[int, int], ...]

    def __post_init__(self) -> None:
        if len(set(self.neurons)) != len(self.neurons):
            dup = next(n for n in self.neurons if self.neurons.count(n) > 1)
            raise ValueError(f"neuron {dup!r} is named twice")
        seen: set[frozenset[int]] = set()
        for a, b in self.edges:
            for end in (a, b):
                if not 0 <= end < len(self.neurons):
                    raise ValueError(f"edge ({a}, {b}): no neuron with index {end}")
            if a == b:
                raise ValueError(f"edge {self.neurons[a]}-{self.neurons[b]}: a neuron cannot couple to itself")
            key = frozenset((a, b))
            if key in seen:
                raise ValueError(f"edge {self.neurons[a]}-{self.neurons[b]}: duplicate edge")
            seen.add(key)
        lonely = [n for i, n in enumerate(self.neurons) if self.degree(i) == 0]
        if lonely:
            raise ValueError(f"neuron {lonely[0]!r} has no edge: every neuron needs an OBB partner")

    @classmethod
    def from_names(cls, neurons: Iterable[str], edges: Iterable[tuple[str, str]]) -> "Topology":
        """Build from neuron names and edges named by their two neurons."""
        names = tuple(neurons)
        index = {n: i for i, n in enumerate(names)}
        pairs = []
        for a, b in edges:
            for end in (a, b):
                if end not in index:
                    raise ValueError(f"edge {a}-{b}: unknown neuron {end!r}")
            pairs.append((index[a], index[b]))
        return cls(names, tuple(pairs))

    def degree(self, neuron: int) -> int:
        """Number of edges (clones) of a neuron."""
        return sum(neuron in edge for edge in self.edges)

    def edge_name(self, edge: int) -> str:
        a, b = self.edges[edge]
        return f"{self.neurons[a]}-{self.neurons[b]}"


#: One oscillatory building block: neurons i and j on one edge.
OBB = Topology(("i", "j"), ((0, 1),))
