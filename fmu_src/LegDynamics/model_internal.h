/* The state of the LegDynamics model: six legs and a body; plain data. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#include "legs_core.h"
typedef struct {
    LegState legs;
} ModelInternal;
#endif
