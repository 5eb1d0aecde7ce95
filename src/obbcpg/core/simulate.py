"""Run an OBB network for a number of updates, with transitions, and keep the trace."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .exact import ExactCpg
from .fast import FastCpg
from .topology import Topology


class DeadlockError(RuntimeError):
    """No neuron fires and no transition is coming: the potentials can never change again."""


@dataclass(frozen=True)
class Trace:
    """Outputs of updates 0..n: `v[k, neuron]` (bool), `M[k, edge, side]` (float), `r[k, neuron]` in force."""

    topology: Topology
    v: np.ndarray
    M: np.ndarray
    r: np.ndarray
    exact_M: list | None = None  #: the exact potentials (Fractions), when run exactly

    def firing(self, neuron: str) -> np.ndarray:
        """The 0/1 output of one neuron over updates 0..n."""
        return self.v[:, self.topology.neurons.index(neuron)]


def simulate(
    topology: Topology,
    reversibilities: Sequence[int],
    potentials: Sequence[Sequence[object]],
    updates: int,
    transitions: Mapping[int, Sequence[int]] | None = None,
    exact: bool = False,
) -> Trace:
    """Run updates 1..`updates` from the initial state (update 0).

    `transitions` maps an update k >= 1 to the reversibilities in force from k on.
    Raises DeadlockError when every neuron is silent with no transition to come.
    """
    transitions = dict(transitions or {})
    for k in transitions:
        if not 1 <= k <= updates:
            raise ValueError(f"transition at update {k}: outside 1..{updates}")
    cpg = (ExactCpg if exact else FastCpg)(topology, reversibilities, potentials)
    v = np.zeros((updates + 1, len(topology.neurons)), dtype=bool)
    M = np.zeros((updates + 1, len(topology.edges), 2))
    r = np.zeros((updates + 1, len(topology.neurons)), dtype=np.int64)
    exact_M = [] if exact else None
    last_transition = max(transitions, default=0)
    for k in range(updates + 1):
        if k:
            cpg.step(transitions.get(k))
        v[k], r[k] = cpg.v, cpg.r
        if exact:
            exact_M.append([tuple(pair) for pair in cpg.M])
        else:
            M[k] = cpg.M
        if not v[k].any() and k >= last_transition:
            potentials = [[round(float(x), 6) for x in pair] for pair in cpg.M]
            raise DeadlockError(
                f"deadlock at update {k}: no neuron is above threshold on all its edges "
                f"(potentials {potentials}), so none can ever fire again"
            )
    if exact:
        M[:] = [[[float(x) for x in pair] for pair in state] for state in exact_M]
    return Trace(topology, v, M, r, exact_M)


@dataclass(frozen=True)
class Orbit:
    """Where a network without transitions ends up: updates before the cycle, cycle length, firings."""

    transient: int  #: updates before the state first repeats
    period: int  #: updates in one cycle of the exact state
    fired: tuple[int, ...]  #: per neuron, how many times it fires in one cycle


def periodic_orbit(
    topology: Topology,
    reversibilities: Sequence[int],
    potentials: Sequence[Sequence[object]],
    max_updates: int = 100_000,
) -> Orbit:
    """Step the exact network until its state repeats (it must: potentials move on a bounded
    lattice of step 1/r'); return the transient, the period and each neuron's firings per cycle.

    Raises ValueError if no state repeats within `max_updates`.
    """
    cpg = ExactCpg(topology, reversibilities, potentials)
    seen: dict[tuple, int] = {}
    fired_at: list[tuple[bool, ...]] = []
    for k in range(max_updates + 1):
        state = tuple(x for pair in cpg.M for x in pair)
        if state in seen:
            start = seen[state]
            cycle = fired_at[start:]
            fired = tuple(sum(v[n] for v in cycle) for n in range(len(topology.neurons)))
            return Orbit(transient=start, period=k - start, fired=fired)
        seen[state] = k
        fired_at.append(cpg.v)
        cpg.step()
    raise ValueError(f"no periodic orbit within {max_updates} updates")
