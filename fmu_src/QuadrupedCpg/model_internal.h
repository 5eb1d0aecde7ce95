/* QuadrupedCpg: the network CPG state (fmu_src/_shared/network_cpg_internal.h). */
#include "../_shared/network_cpg_internal.h"
