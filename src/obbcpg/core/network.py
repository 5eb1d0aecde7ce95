"""A legged CPG network read from a TOML file in models/ (paper Section III.C, docs/network.md).

The file names the neurons (in groups such as `flexor` and `extensor`, one reversibility
per group), the legs (one flexor and one extensor neuron each), the OBB edges, and named
presets. A preset is written the SMER way (Section II.A): a reversibility per group and
the resources each edge holds. Its start potentials are derived here, exactly, so that
the neural network fires like the SMER graph it came from:

    M_a = theta_a + (held_a - r_a + 1/2) / r',    M_b = 1 - M_a

on an edge a-b holding e = r_a + r_b - 1 resources, held_a of them on a's side. Neuron a
is then above its threshold on that edge exactly when it holds at least r_a resources,
and each firing moves the potentials by one SMER hand-over (r_a / r'), so the 1/2 keeps
every potential half a lattice step away from its threshold: no ties, no float trouble.

The network itself is a `Topology` run by `ExactCpg` / `FastCpg`; nothing here steps it.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Mapping

import numpy as np

from .files import read_toml
from .params import EdgeParams, check_reversibility
from .simulate import Orbit, periodic_orbit
from .smer import check_edge
from .topology import Topology

#: The two groups every leg has a neuron in: swing (flexor) and stance (extensor).
LEG_GROUPS = ("flexor", "extensor")


@dataclass(frozen=True)
class Preset:
    """A named initial state: reversibility per group, SMER resources and the potentials they give."""

    name: str
    r_by_group: dict[str, int]
    held: tuple[tuple[int, int], ...]  #: SMER resources (held by a, held by b) per edge
    potentials: tuple[tuple[Fraction, Fraction], ...]  #: exact (M_a, M_b) per edge
    description: str = ""
    orbit: Orbit | None = None  #: where the network goes from this state (checked at load)


def held_to_potentials(r_a: int, r_b: int, held_a: int) -> tuple[Fraction, Fraction]:
    """Exact start potentials of edge a-b whose a side holds `held_a` of r_a + r_b - 1 resources."""
    p = EdgeParams.derive(r_a, r_b)
    m_a = p.theta_a + Fraction(2 * (held_a - r_a) + 1, 2 * p.r_prime)
    return m_a, 1 - m_a


def toward(r_a: int, r_b: int) -> int:
    """Resources held by a on an edge oriented toward a: r_a plus half of the other r_b - 1 spare,
    so a can fire and the potentials sit mid-way in a's firing range."""
    return r_a + (r_b - 1) // 2


class NetworkModel:
    """A CPG network from a TOML file: topology, groups, legs and presets."""

    def __init__(self, path: Path, data: dict):
        self.path = Path(path)
        self.name = str(data.get("name", self.path.stem))
        self.description = str(data.get("description", ""))
        self.groups, self.group_of = self._read_groups(data)
        self.topology = self._read_edges(data)
        self.legs, self.flexor, self.extensor, self.reference_leg = self._read_legs(data)
        self._presets = self._read_presets(data)

    # -- reading -------------------------------------------------------------------------
    def _where(self, entry: str) -> str:
        return f"{self.path}: {entry}"

    def _read_groups(self, data: dict) -> tuple[dict[str, tuple[str, ...]], dict[str, str]]:
        groups = data.get("groups")
        if not isinstance(groups, dict) or not groups:
            raise ValueError(self._where("[groups] is missing: name the neurons of each group"))
        out: dict[str, tuple[str, ...]] = {}
        group_of: dict[str, str] = {}
        for group, names in groups.items():
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or not names:
                raise ValueError(self._where(f"groups.{group} = {names!r}: must be a list of neuron names"))
            for n in names:
                if n in group_of:
                    raise ValueError(self._where(f"groups.{group}: neuron {n!r} is already in group {group_of[n]!r}"))
                group_of[n] = group
            out[group] = tuple(names)
        return out, group_of

    def _read_edges(self, data: dict) -> Topology:
        edges = data.get("edges")
        if not isinstance(edges, list) or not edges:
            raise ValueError(self._where("edges is missing: list the OBB edges as [a, b] pairs"))
        neurons = tuple(self.group_of)
        index = {n: i for i, n in enumerate(neurons)}
        pairs: list[tuple[int, int]] = []
        seen: dict[frozenset[int], int] = {}
        for e, pair in enumerate(edges):
            if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
                raise ValueError(self._where(f"edges[{e}] = {pair!r}: must be a pair of neuron names"))
            for end in pair:
                if end not in index:
                    raise ValueError(self._where(f"edges[{e}] = {pair!r}: unknown neuron {end!r}"))
            a, b = index[pair[0]], index[pair[1]]
            if a == b:
                raise ValueError(self._where(f"edges[{e}] = {pair!r}: a neuron cannot couple to itself"))
            key = frozenset((a, b))
            if key in seen:
                raise ValueError(self._where(f"edges[{e}] = {pair!r}: duplicate of edges[{seen[key]}]"))
            seen[key] = e
            pairs.append((a, b))
        try:
            return Topology(neurons, tuple(pairs))
        except ValueError as error:
            raise ValueError(self._where(str(error))) from None

    def _read_legs(self, data: dict):
        for group in LEG_GROUPS:
            if group not in self.groups:
                raise ValueError(self._where(f"groups.{group} is missing: every leg needs a {group} neuron"))
        legs = data.get("legs")
        if not isinstance(legs, dict) or not legs:
            raise ValueError(self._where("[legs] is missing: give each leg its flexor and extensor neuron"))
        reference = legs.get("reference")
        table = {name: spec for name, spec in legs.items() if name != "reference"}
        flexor: dict[str, int] = {}
        extensor: dict[str, int] = {}
        for leg, spec in table.items():
            if not isinstance(spec, dict) or set(spec) != set(LEG_GROUPS):
                raise ValueError(self._where(f"legs.{leg} = {spec!r}: must name exactly a flexor and an extensor"))
            for group, out in (("flexor", flexor), ("extensor", extensor)):
                neuron = spec[group]
                if self.group_of.get(neuron) != group:
                    raise ValueError(self._where(f"legs.{leg}.{group} = {neuron!r}: not a neuron of groups.{group}"))
                if neuron in flexor.values() or neuron in extensor.values():
                    raise ValueError(self._where(f"legs.{leg}.{group} = {neuron!r}: already used by another leg"))
                out[leg] = self.topology.neurons.index(neuron)
            f, x = flexor[leg], extensor[leg]
            if (f, x) not in self.topology.edges and (x, f) not in self.topology.edges:
                raise ValueError(self._where(f"legs.{leg}: no edge between {spec['flexor']!r} and {spec['extensor']!r}"))
        if reference is None:
            reference = next(iter(table))
        if not isinstance(reference, str) or reference not in table:
            raise ValueError(self._where(f"legs.reference = {reference!r}: not a leg (legs: {', '.join(table)})"))
        return tuple(table), flexor, extensor, reference

    def _read_presets(self, data: dict) -> dict[str, Preset]:
        presets = data.get("presets")
        if not isinstance(presets, dict) or not presets:
            raise ValueError(self._where("[presets] is missing: define at least one initial state"))
        return {name: self._read_preset(name, spec) for name, spec in presets.items()}

    def _read_preset(self, name: str, spec: dict) -> Preset:
        where = f"presets.{name}"
        if not isinstance(spec, dict):
            raise ValueError(self._where(f"{where} = {spec!r}: must be a table"))
        unknown = set(spec) - {"description", "r", "held", "order"}
        if unknown:
            raise ValueError(self._where(f"{where}.{sorted(unknown)[0]}: unknown entry (use description, r, held, order)"))
        r_spec = spec.get("r")
        if not isinstance(r_spec, dict):
            raise ValueError(self._where(f"{where}.r is missing: give a reversibility per group"))
        try:
            r_by_group = self._check_groups(r_spec, f"{where}.r")
            r = self.reversibilities(r_by_group)
        except ValueError as error:
            raise ValueError(self._where(str(error))) from None
        names = self.topology.neurons
        held: list[tuple[int, int] | None] = [None] * len(self.topology.edges)
        by_name = {}
        for e, (a, b) in enumerate(self.topology.edges):
            by_name[(names[a], names[b])] = (e, 0)
            by_name[(names[b], names[a])] = (e, 1)
        held_spec = spec.get("held", {})
        if not isinstance(held_spec, dict):
            raise ValueError(self._where(f"{where}.held = {held_spec!r}: must be a table of edge = count"))
        for key, count in held_spec.items():
            ends = tuple(key.split("-", 1)) if "-" in key else (key,)
            if ends not in by_name:
                raise ValueError(self._where(f"{where}.held.{key}: no such edge (write it as A-B with A holding the count)"))
            e, side = by_name[ends]
            a, b = self.topology.edges[e]
            total = r[a] + r[b] - 1
            if isinstance(count, bool) or not isinstance(count, int) or not 0 <= count <= total:
                raise ValueError(self._where(f"{where}.held.{key} = {count!r}: must be a whole number in 0..{total} (r_a + r_b - 1)"))
            held[e] = (count, total - count) if side == 0 else (total - count, count)
        order = spec.get("order", [])
        if not isinstance(order, list) or any(n not in names for n in order):
            bad = next((n for n in order if n not in names), order) if isinstance(order, list) else order
            raise ValueError(self._where(f"{where}.order: {bad!r} is not a neuron"))
        rank = {n: i for i, n in enumerate(order)}
        for e, (a, b) in enumerate(self.topology.edges):
            if held[e] is not None:
                continue
            if names[a] not in rank or names[b] not in rank:
                missing = names[a] if names[a] not in rank else names[b]
                raise ValueError(self._where(
                    f"{where}: edge {self.topology.edge_name(e)} has no resources: list it in held, or {missing!r} in order"))
            first, second = (a, b) if rank[names[a]] < rank[names[b]] else (b, a)
            n_first = toward(r[first], r[second])
            n_second = r[a] + r[b] - 1 - n_first
            held[e] = (n_first, n_second) if first == a else (n_second, n_first)
        for e, ((a, b), (h_a, h_b)) in enumerate(zip(self.topology.edges, held)):
            try:
                check_edge(self.topology.edge_name(e), r[a], r[b], h_a, h_b)
            except ValueError as error:
                raise ValueError(self._where(f"{where}: {error}")) from None
        potentials = tuple(held_to_potentials(r[a], r[b], h_a) for (a, b), (h_a, _) in zip(self.topology.edges, held))
        orbit = self.check_start(r, potentials, f"{where}")
        return Preset(name, r_by_group, tuple(held), potentials, str(spec.get("description", "")), orbit)

    def _check_groups(self, values: Mapping[str, object], where: str) -> dict[str, int]:
        missing = [g for g in self.groups if g not in values]
        if missing:
            raise ValueError(f"{where}: no reversibility for group {missing[0]!r}")
        unknown = [g for g in values if g not in self.groups]
        if unknown:
            raise ValueError(f"{where}.{unknown[0]}: unknown group (groups: {', '.join(self.groups)})")
        return {g: check_reversibility(f"{where}.{g}", values[g]) for g in self.groups}

    # -- public --------------------------------------------------------------------------
    @property
    def preset_names(self) -> tuple[str, ...]:
        return tuple(self._presets)

    def preset(self, name: str) -> Preset:
        """The preset called `name`, or ValueError naming the file and listing the valid names."""
        if name not in self._presets:
            raise ValueError(self._where(f"no preset {name!r}; valid presets: {', '.join(self._presets)}"))
        return self._presets[name]

    def reversibilities(self, r_by_group: Mapping[str, object]) -> tuple[int, ...]:
        """One reversibility per neuron from one per group, e.g. {"flexor": 5, "extensor": 1}."""
        r = self._check_groups(r_by_group, "reversibility")
        return tuple(r[self.group_of[n]] for n in self.topology.neurons)

    def check_start(self, reversibilities, potentials, what: str = "start state") -> Orbit:
        """Run the exact network to its periodic orbit; ValueError naming the neuron that never
        fires in it (deadlock or starvation), else the orbit."""
        orbit = periodic_orbit(self.topology, reversibilities, potentials)
        for n, count in enumerate(orbit.fired):
            if count == 0:
                raise ValueError(self._where(
                    f"{what}: neuron {self.topology.neurons[n]} never fires: after {orbit.transient} updates "
                    f"the network repeats a cycle of {orbit.period} without it (deadlock or starvation)"))
        return orbit

    def leg_arrays(self, v):
        """(swing, stance): flexor and extensor outputs, shape (updates, legs), from v[update, neuron]."""
        v = np.asarray(v)
        swing = v[:, [self.flexor[leg] for leg in self.legs]]
        stance = v[:, [self.extensor[leg] for leg in self.legs]]
        return swing, stance


def load(path: str | Path) -> NetworkModel:
    """Read and check a network file; ValueError naming the file, the entry and the value."""
    path = Path(path)
    return NetworkModel(path, read_toml(path, "network"))
