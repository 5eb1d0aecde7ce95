/* The state of the ObbCpg model: one OBB (two neurons i, j, one edge); plain data. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#include "cpg_core.h"
typedef struct {
    CpgState cpg;
    double period; /* s, update_period in force since initialisation */
} ModelInternal;
#endif
