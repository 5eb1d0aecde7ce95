"""The model side of every network CPG FMU: one flexor/extensor OBB per leg of a network file.

The network (neurons, edges, groups, legs, presets) comes from the file the FMU's
manifest names; the variables from `fmu_src/_shared/network_cpg.toml`. All flexors share
r_flexor and all extensors r_extensor; a transition adds dr while s is true (eq. 3).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from ..core.fast import FastCpg
from ..core.network import NetworkModel, load
from .slave import CpgSlave


@lru_cache(maxsize=None)
def network(path: str) -> NetworkModel:
    """The network file, read once per process."""
    return load(Path(path))


class NetworkCpg(CpgSlave):
    """Outputs flexor_<leg>, extensor_<leg> (1.0 firing, 0.0 silent) and the reversibilities in force."""

    def make_cpg(self) -> FastCpg:
        net = self.net = network(str(self.data_file(self.declaration.network)))
        preset = net.preset(self.gait)
        wanted = {"flexor": self.r_flexor, "extensor": self.r_extensor}
        r = net.reversibilities(wanted)
        if dict(preset.r_by_group) != wanted:
            net.check_start(r, preset.potentials, f"preset {self.gait!r} with r_flexor = {self.r_flexor}, "
                                                   f"r_extensor = {self.r_extensor}")
        self._outputs = [(f"flexor_{leg}", net.flexor[leg]) for leg in net.legs] + \
                        [(f"extensor_{leg}", net.extensor[leg]) for leg in net.legs]
        first = net.legs[0]
        self._group_neuron = {"flexor": net.flexor[first], "extensor": net.extensor[first]}
        return FastCpg(net.topology, r, preset.potentials)

    def reversibilities_in_force(self, t: float) -> tuple[int, ...]:
        r = {"flexor": self.r_flexor + self.s_flexor * self.dr_flexor,
             "extensor": self.r_extensor + self.s_extensor * self.dr_extensor}
        for group, value in r.items():
            if value < 1:
                raise ValueError(f"effective r_{group} = {value} at t = {t:g} s; a reversibility must be >= 1")
        return self.net.reversibilities(r)

    def publish(self) -> None:
        v, r = self.cpg.v, self.cpg.r
        for name, neuron in self._outputs:
            setattr(self, name, float(v[neuron]))
        self.r_flexor_eff = r[self._group_neuron["flexor"]]
        self.r_extensor_eff = r[self._group_neuron["extensor"]]
