"""The kinds of FMU (a manifest's `kind`), each declared once with what every layer needs of it.

A kind says which manifest keys it takes, what it is to a co-simulation (its role), where
its `{leg}` legs come from, whether it is a physical body, the Python slave its script
subclasses, the model-maths C files and engines its native flavour compiles and links, the
section of `model_data.h` codegen writes for it and the reference generator that computes
it by the independent path. Whatever belongs to a higher layer is named here by a key its
layer resolves in one table of its own: `Kind.reference` in conformance.reference.GENERATORS;
`Kind.data_section` in fmi.native.codegen.DATA_SECTIONS and `Kind.libraries` in
fmi.native.build.LIBRARIES (tests/fmi/test_kinds.py holds every kind to an entry in each).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

_PACKAGE = __name__.split(".")[0]  #: obbcpg, or the _obbcpg_<hash> copy an FMU carries
#: The manifest keys that name a data file (a body gets its files by these keys: core.body.Body.build).
FILE_KEYS = ("network", "leg_parameters", "mjcf")
#: Roles: a CPG (its outputs drive a body), a body the CPG drives, a source of signals.
CPG, BODY, SOURCE = "cpg", "body", "signal source"
#: Where a kind's legs (the `{leg}` of its variable names) come from: its network file, or
#: the leg model's six legs (core.legs.LEGS).
NETWORK, LEG_MODEL = "network", "leg model"
#: Manifest keys that belong to some kinds only, and what each holds (said when one is missing).
KEYS = {
    "network": "network = <its network file>",
    "leg_parameters": "leg_parameters = <its leg parameter file>",
    "mjcf": "mjcf = <its MJCF file>",
    "table": "a [table] with time and one column per output",
}


@dataclass(frozen=True)
class Kind:
    """One kind of FMU."""

    name: str  #: the manifest's `kind`
    noun: str  #: what it is, in messages ("a MuJoCo body")
    role: str  #: CPG, BODY or SOURCE
    slave: str  #: "module:Class" of the Python slave its FMU's script subclasses (imported on demand)
    reference: str  #: its generator in conformance.reference.GENERATORS
    required: tuple[str, ...] = ()  #: keys of KEYS its manifest must give
    optional: tuple[str, ...] = ()  #: keys of KEYS its manifest may give
    legs: str | None = None  #: NETWORK, LEG_MODEL or None (no legs)
    physical: bool = False  #: a body whose contacts the ground decides (analysis samples them mid-update)
    commands: tuple[str, ...] = ()  #: a body's inputs per leg ("{leg}" expanded, leg after leg, in this order)
    c_sources: tuple[str, ...] = ()  #: model-maths C files of fmi/native/models/ compiled beside its model.c
    libraries: tuple[str, ...] = ()  #: engines its native flavour links (fmi.native.build.LIBRARIES)
    data_section: str | None = None  #: its model_data.h section (fmi.native.codegen.DATA_SECTIONS), if any
    body: str | None = None  #: a body's "module:Class" in core (a core.body.Body), relative to the package

    @property
    def body_module(self) -> str | None:
        """The core module holding its body ("core.legs"), relative to the package; None if it has none."""
        return self.body.split(":")[0] if self.body else None

    def body_class(self) -> type:
        """Its body class, from the package this module belongs to (obbcpg, or an FMU's bundled copy)."""
        module, name = self.body.split(":")
        return getattr(importlib.import_module(f"{_PACKAGE}.{module}"), name)

    @property
    def keys(self) -> tuple[str, ...]:
        """The keys of KEYS its manifest may hold."""
        return self.required + self.optional

    def slave_class(self) -> type:
        """The Python slave class (imported now: fmi's slaves import the declarations, which import this)."""
        module, name = self.slave.split(":")
        return getattr(importlib.import_module(module), name)


_COMMANDS = ("flexor_{leg}", "extensor_{leg}")
#: Every kind, by name.
REGISTRY: dict[str, Kind] = {k.name: k for k in (
    Kind("obb", "an OBB", CPG, "obbcpg.fmi.slave:CpgSlave", "obb", c_sources=("cpg_core.c",)),
    Kind("network_cpg", "a network CPG", CPG, "obbcpg.fmi.network_cpg:NetworkCpg", "network_cpg",
         required=("network",), legs=NETWORK, c_sources=("cpg_core.c",), data_section="network"),
    Kind("legs", "a leg model", BODY, "obbcpg.fmi.plant:PlantSlave", "body", required=("leg_parameters",),
         legs=LEG_MODEL, commands=_COMMANDS, c_sources=("legs_core.c", "stability.c"), data_section="legs",
         body="core.legs:LegModel"),
    Kind("mujoco", "a MuJoCo body", BODY, "obbcpg.fmi.plant:PlantSlave", "body", required=("mjcf",),
         legs=LEG_MODEL, physical=True, commands=_COMMANDS, c_sources=("mujoco_body.c", "stability.c"),
         libraries=("mujoco",), data_section="mujoco", body="core.mujoco_body:MujocoBody"),
    Kind("signal_table", "a signal table", SOURCE, "obbcpg.fmi.slave:Slave", "signal_table", required=("table",),
         data_section="table"),
)}


def kind_named(name: object) -> Kind:
    """The kind of that name; ValueError naming the value and the known kinds."""
    found = REGISTRY.get(name) if isinstance(name, str) else None
    if found is None:
        raise ValueError(f"kind = {name!r}: must be one of {', '.join(REGISTRY)}")
    return found


def resolve(kind: Kind, key: str, table: dict, where: str):
    """`table[key]`: the entry that `where`, a table of a higher layer, holds for one of the
    kind's keys; ValueError naming the kind when it holds none."""
    if key not in table:
        raise ValueError(f"kind {kind.name!r}: {key!r} is not one of {where} ({', '.join(table)})")
    return table[key]
