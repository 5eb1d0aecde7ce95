/* HexapodCpg: the network CPG of its fmu.toml network, compiled in (fmu_src/_shared/network_cpg_model.c). */
#include "../_shared/network_cpg_model.c"
