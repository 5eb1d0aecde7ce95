"""HexapodCpg.fmu: the network CPG of models/hexapod.toml (variables in fmu.toml)."""

from obbcpg.fmi import network_cpg, pythonfmu2


class HexapodCpg(network_cpg.NetworkCpg, pythonfmu2.PythonFmu2Slave):
    """Six flexor/extensor OBBs glued by inter-flexor edges."""
