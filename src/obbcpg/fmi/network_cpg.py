"""The model side of every network CPG FMU: one flexor/extensor OBB per leg of a network file.

The network (neurons, edges, groups, legs, presets) comes from the file the FMU's
manifest names; the variables from `fmu_src/_shared/network_cpg.toml`. All flexors share
r_flexor and all extensors r_extensor; a transition adds dr while s is true (eq. 3).
"""

from __future__ import annotations

from ..core.fast import FastCpg
from ..core.transition import in_force
from .declarations import network_file
from .slave import CpgSlave, check_effective


class NetworkCpg(CpgSlave):
    """Outputs flexor_<leg>, extensor_<leg> (1.0 firing, 0.0 silent) and the reversibilities in force."""

    def make_cpg(self) -> FastCpg:
        net = self.net = network_file(str(self.data_file(self.declaration.network)))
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

    def restore_model(self, state) -> None:
        """The network's state, with one reversibility per group (all flexors, all extensors)."""
        super().restore_model(state)
        r = self.cpg.r
        if tuple(r) != self.net.reversibilities({g: r[n] for g, n in self._group_neuron.items()}):
            raise ValueError("reversibilities in force are not one per group")

    def reversibilities_in_force(self, t: float) -> tuple[int, ...]:
        r = {"flexor": in_force(self.r_flexor, self.s_flexor, self.dr_flexor),
             "extensor": in_force(self.r_extensor, self.s_extensor, self.dr_extensor)}
        for group, value in r.items():
            check_effective(f"r_{group}", value, t)
        return self.net.reversibilities(r)

    def publish(self) -> None:
        v, r = self.cpg.v, self.cpg.r
        for name, neuron in self._outputs:
            setattr(self, name, float(v[neuron]))
        self.r_flexor_eff = r[self._group_neuron["flexor"]]
        self.r_extensor_eff = r[self._group_neuron["extensor"]]
