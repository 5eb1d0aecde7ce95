/* SignalTable: outputs that play a table of values over time (the [table] of fmu.toml,
 * compiled into model_data.h); the semantics of fmu_src/SignalTable/SignalTable.py. After
 * the step ending at t, and after initialisation (t = start), each output holds the
 * table's last value listed at a time <= t, within a relative 1e-9 of max(|t|, h).
 * Knows nothing of FMI (model.h). */
#include <math.h>
#include <stdio.h>

#include "model.h"
#include "model_data.h"

/* The row in force at t (s) after a step of h (s): binary search, O(log rows) per call. */
static int32_t row_at(double t, double h) {
    double reach = t + 1e-9 * fmax(fabs(t), h);
    int32_t low = 0, high = TABLE_N_ROWS; /* the first row listed after reach */
    while (low < high) {
        int32_t middle = low + (high - low) / 2;
        if (TABLE_TIMES[middle] <= reach) low = middle + 1; else high = middle;
    }
    return low > 0 ? low - 1 : 0;
}

static void publish(ModelState *s) {
    const double *row = TABLE_VALUES[s->model.row];
    for (int vr = 0; vr < N_VARIABLES; vr++) {
        switch (MODEL_VARIABLES[vr].type) {
        case MODEL_REAL: s->values.real[vr] = row[vr]; break;
        case MODEL_INTEGER: s->values.integer[vr] = (int32_t)row[vr]; break;
        case MODEL_BOOLEAN: s->values.boolean[vr] = row[vr] != 0.0; break;
        default: break; /* a signal table has no String (the declaration refuses one) */
        }
    }
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    (void)w; /* no workspace: the table is constant data */
    if (!isfinite(s->start_time)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "start time = %g s: must be finite", s->start_time);
        return false;
    }
    s->model.row = row_at(s->start_time, 0.0);
    publish(s);
    return true;
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    (void)w; /* t and h checked by the shared wrapper (step_arguments: finite, the instance's time, h > 0) */
    if (s->model.row < 0 || s->model.row >= TABLE_N_ROWS) { /* only a restored state could hold one */
        snprintf(msg, MODEL_MESSAGE_MAX, "row %d is not a row of this table (0..%d)", (int)s->model.row,
                 TABLE_N_ROWS - 1);
        return MODEL_ERROR;
    }
    s->model.row = row_at(t + h, h);
    publish(s);
    return MODEL_OK;
}

/* No output echoes a parameter: after a refused initialisation the outputs keep their starts. */
void model_show_requested(ModelState *s) { (void)s; }

/* A restored state: its row one of the table's, and the row in force at the instance's time
 * (between the row at t exactly and the one a step of h = t - start reaches, the widest
 * tolerance a step to t can have). */
bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    int32_t row = s->model.row;
    if (row < 0 || row >= TABLE_N_ROWS) {
        snprintf(msg, MODEL_MESSAGE_MAX, "row %d is not a row of this table (0..%d)", (int)row, TABLE_N_ROWS - 1);
        return false;
    }
    if (!isfinite(s->time) || row < row_at(s->time, 0.0) || row > row_at(s->time, fabs(s->time - s->start_time))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "row %d is not the row in force at t = %g s", (int)row, s->time);
        return false;
    }
    return true;
}

/* The outputs of the row shown. */
void model_publish(ModelState *s, ModelWorkspace *w) { (void)w; publish(s); }
