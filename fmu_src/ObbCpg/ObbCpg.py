"""ObbCpg.fmu: one oscillatory building block, neurons i and j (variables in fmu.toml)."""

from obbcpg.core import fast, params, topology, transition
from obbcpg.fmi import pythonfmu2, slave


class ObbCpg(slave.CpgSlave, pythonfmu2.PythonFmu2Slave):
    """Two coupled discrete-time neurons i, j; a transition adds dr to r while s is true."""

    def make_cpg(self):
        return fast.FastCpg(topology.OBB, (self.r_i, self.r_j), [(self.M_i_start, self.M_j_start)])

    def reversibilities_in_force(self, t):
        r = (transition.in_force(self.r_i, self.s_i, self.dr_i), transition.in_force(self.r_j, self.s_j, self.dr_j))
        for name, value in zip(("r_i", "r_j"), r):
            slave.check_effective(name, value, t)
        return r

    def publish(self):
        cpg = self.cpg
        self.v_i, self.v_j = (float(x) for x in cpg.v)
        self.M_i, self.M_j = (float(x) for x in cpg.M[0])
        self.r_i_eff, self.r_j_eff = cpg.r
        p = params.EdgeParams.derive(*cpg.r)
        self.theta_i, self.theta_j, self.w_ij, self.w_ji = (float(x) for x in (p.theta_a, p.theta_b, p.w_ab, p.w_ba))
