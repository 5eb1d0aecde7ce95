/* The state of a network CPG model (HexapodCpg, QuadrupedCpg): plain data, fixed size. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#include "cpg_core.h"
typedef struct {
    CpgState cpg;    /* potentials, reversibilities in force, outputs, update counter */
    double period;   /* s, update_period in force since initialisation */
} ModelInternal;
#endif
