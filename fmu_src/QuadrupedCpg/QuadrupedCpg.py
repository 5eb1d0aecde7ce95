"""QuadrupedCpg.fmu: the network CPG of models/quadruped.toml (variables in fmu.toml)."""

from obbcpg.fmi import network_cpg, pythonfmu2


class QuadrupedCpg(network_cpg.NetworkCpg, pythonfmu2.PythonFmu2Slave):
    """Four flexor/extensor OBBs, flexors on a ring."""
