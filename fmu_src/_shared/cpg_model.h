/* What the CPG models' glue (fmu_src/ObbCpg/model.c, fmu_src/_shared/network_cpg_model.c)
 * shares: starting the core and stepping it with the update period in force, then
 * publishing the outputs by the includer's own publish(s). Knows nothing of FMI (model.h). */
#ifndef OBBCPG_CPG_MODEL_H
#define OBBCPG_CPG_MODEL_H
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "model_data.h"

static void publish(ModelState *s);

/* Start the core from per-neuron r and potentials M; the update_period parameter (s) is in
 * force from now on. false with one line in msg when the core refuses. */
static bool cpg_model_start(ModelState *s, const CpgTopology *t, const long long *r, const double (*M)[2],
                            char msg[MODEL_MESSAGE_MAX]) {
    if (cpg_init(&s->model.cpg, t, r, M, msg, MODEL_MESSAGE_MAX)) return false;
    s->model.period = s->values.real[VR_update_period];
    publish(s);
    return true;
}

/* How many updates fall inside the step from t to t + h (s): < 0 refused (msg written),
 * also when there are more than MODEL_MAX_WORK_PER_STEP. */
static long long cpg_model_due(const ModelState *s, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    double period = s->model.period;
    double due = floor((t + h - s->start_time) / period + CPG_TIME_TOLERANCE) - (double)s->model.cpg.k;
    if (due > MODEL_MAX_WORK_PER_STEP) {
        snprintf(msg, MODEL_MESSAGE_MAX, "step of h = %g s needs %g updates of update_period = %g s; at most %d per step",
                 h, due, period, MODEL_MAX_WORK_PER_STEP);
        return -1;
    }
    return cpg_updates_due(&s->model.cpg, s->start_time, period, t, h, msg, MODEL_MESSAGE_MAX);
}

/* Is the effective reversibility r of `name` (r_i, r_flexor, ...) valid at t = at (s)?
 * 1 .. INT32_MAX (an Integer: the r_*_eff outputs show it); one line in msg if not. */
static bool cpg_model_effective(const char *name, long long r, double at, char msg[MODEL_MESSAGE_MAX]) {
    if (r >= 1 && r <= INT32_MAX) return true;
    snprintf(msg, MODEL_MESSAGE_MAX, "effective %s = %lld at t = %g s; a reversibility must be %s", name, r, at,
             r < 1 ? ">= 1" : "<= 2147483647");
    return false;
}

/* The reversibility in force (eq. 3): r + s * dr, the C of obbcpg.core.transition.in_force. */
static long long cpg_model_in_force(int32_t r, bool s, int32_t dr) { return (long long)r + (s ? dr : 0); }

/* cpg_model_in_force into *out when it is an Integer (the value an r_*_eff output asks for). */
static void cpg_model_requested(int32_t r, bool s, int32_t dr, int32_t *out) {
    long long value = cpg_model_in_force(r, s, dr);
    if (value >= INT32_MIN && value <= INT32_MAX) *out = (int32_t)value;
}

/* model_check_state of a CPG model on network t: the update period in force is the
 * parameter's, the core state is valid with every r an Integer, and the update counter is
 * the one the time gives. */
static bool cpg_model_check(const ModelState *s, const CpgTopology *t, char msg[MODEL_MESSAGE_MAX]) {
    const CpgState *c = &s->model.cpg;
    double period = s->model.period;
    if (memcmp(&period, &s->values.real[VR_update_period], sizeof period) != 0 ||
        cpg_check_update_period("update_period", period, msg, MODEL_MESSAGE_MAX)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "update period in force is not the parameter's");
        return false;
    }
    if (cpg_check_state(c, t, INT32_MAX, msg, MODEL_MESSAGE_MAX)) return false;
    if (cpg_last_update_within(s->time - s->start_time, period) != c->k) {
        snprintf(msg, MODEL_MESSAGE_MAX, "update counter k = %lld at t = %g s", c->k, s->time);
        return false;
    }
    return true;
}

void model_publish(ModelState *s, ModelWorkspace *w) { (void)w; publish(s); }

/* The updates of the step from t to t + h with per-neuron r in force, then publish. */
static ModelStatus cpg_model_step(ModelState *s, const CpgTopology *t, double time, double h, const long long *r,
                                  char msg[MODEL_MESSAGE_MAX]) {
    if (cpg_do_step(&s->model.cpg, t, s->start_time, s->model.period, time, h, r, msg, MODEL_MESSAGE_MAX) < 0)
        return MODEL_DISCARD;
    publish(s);
    return MODEL_OK;
}
#endif
