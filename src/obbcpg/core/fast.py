"""The fast arithmetic: the same OBB network in float64 numpy arrays.

It must fire exactly like `exact.ExactCpg`. Floats put a potential that lies exactly
on its threshold at +-1e-16, so "above threshold" here means M - theta > TIE (1e-9);
exact potentials are never closer than ~1e-6 to a threshold without being on it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .exact import check_potentials, check_reversibilities
from .params import EdgeParams
from .topology import Topology

#: Distance from a threshold (potential units) below which a potential counts as on it.
TIE = 1e-9


class FastCpg:
    """An OBB network stepped in float64: a few vector operations per update, O(edges)."""

    def __init__(self, topology: Topology, reversibilities: Sequence[int], potentials: Sequence[Sequence[object]]):
        self.topology = topology
        edges = np.array(topology.edges, dtype=np.intp).reshape(-1, 2)
        self._ends = edges.ravel()  # a0, b0, a1, b1, ...: one entry per clone
        self._a, self._b = edges[:, 0].copy(), edges[:, 1].copy()
        self._n = len(topology.neurons)
        self._degree = np.bincount(self._ends, minlength=self._n)
        self.M = np.array([[float(x) for x in pair] for pair in check_potentials(topology, potentials)])
        self.k = 0
        self._set_r(check_reversibilities(topology, reversibilities))
        self.v = self._fire()

    def _set_r(self, r: tuple[int, ...]) -> None:
        self.r = r
        cache: dict[tuple[int, int], EdgeParams] = {}
        params = [cache.setdefault((r[a], r[b]), EdgeParams.derive(r[a], r[b])) for a, b in self.topology.edges]
        self._theta = np.array([[float(p.theta_a), float(p.theta_b)] for p in params]).reshape(-1, 2) + TIE
        # delta_a = -w_ab v_a + w_ba v_b per edge
        self._minus_w_ab = np.array([-float(p.w_ab) for p in params])
        self._w_ba = np.array([float(p.w_ba) for p in params])

    def _fire(self) -> np.ndarray:
        above = (self.M > self._theta).ravel()
        return np.bincount(self._ends, above, self._n) == self._degree

    def step(self, reversibilities: Sequence[int] | None = None) -> np.ndarray:
        """Advance one update (same contract as `ExactCpg.step`); returns the firing vector."""
        delta = self._minus_w_ab * self.v[self._a]
        delta += self._w_ba * self.v[self._b]
        self.M[:, 0] += delta  # a's side
        self.M[:, 1] -= delta  # b's side
        if reversibilities is not None and tuple(reversibilities) != self.r:
            self._set_r(check_reversibilities(self.topology, reversibilities))
        self.k += 1
        self.v = self._fire()
        return self.v

    def get_state(self) -> dict:
        """Everything that determines the future: update counter, potentials, reversibilities, outputs."""
        return {"k": self.k, "M": self.M.tolist(), "r": list(self.r), "v": self.v.tolist()}

    def set_state(self, state: dict) -> None:
        """Restore a state from `get_state`, checked in full first: 0 <= k < 2**62, finite potentials
        (one pair per edge), one reversibility 1..2**31 - 1 per neuron, and the outputs those the
        potentials give. ValueError naming what is not, nothing changed."""
        try:
            k, M, r, v = state["k"], np.array(state["M"], dtype=float), list(state["r"]), list(state["v"])
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"network state: malformed ({error!r})") from None
        if type(k) is not int or not 0 <= k < 2**62:
            raise ValueError(f"update counter k = {k!r}: must lie in 0..{2**62 - 1}")
        if M.shape != self.M.shape or not np.isfinite(M).all():
            raise ValueError(f"potentials: need {len(self.M)} finite pairs")
        if len(r) != self._n or any(type(x) is not int or not 1 <= x < 2**31 for x in r):
            raise ValueError(f"reversibilities in force {r!r}: need {self._n} whole numbers in 1..2147483647")
        if len(v) != self._n or any(type(x) is not bool for x in v):
            raise ValueError(f"outputs {v!r}: need {self._n} booleans")
        before = self.k, self.M, self.r, self._theta, self._minus_w_ab, self._w_ba, self.v
        self.k, self.M = k, M
        self._set_r(tuple(r))
        self.v = self._fire()
        if self.v.tolist() != v:
            self.k, self.M, self.r, self._theta, self._minus_w_ab, self._w_ba, self.v = before
            raise ValueError("outputs are not those of the potentials and reversibilities")
