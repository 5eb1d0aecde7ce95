/* The state of the SignalTable model: which row of the table is shown; plain data. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#include <stdint.h>
typedef struct {
    int32_t row; /* the row of TABLE_VALUES the outputs show */
} ModelInternal;
#endif
