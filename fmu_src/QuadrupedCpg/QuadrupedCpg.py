"""QuadrupedCpg.fmu: the network CPG of models/quadruped.toml (variables in fmu.toml)."""

from obbcpg.fmi import network_cpg, pythonfmu2

pythonfmu2.hold_script_globals(globals())


class QuadrupedCpg(network_cpg.NetworkCpg, pythonfmu2.PythonFmu2Slave):
    """Four flexor/extensor OBBs, flexors on a ring."""
