/* What the CPG models' glue (fmu_src/ObbCpg/model.c, fmu_src/_shared/network_cpg_model.c)
 * shares: starting the core and stepping it with the update period in force, then
 * publishing the outputs by the includer's own publish(s). Knows nothing of FMI (model.h). */
#ifndef OBBCPG_CPG_MODEL_H
#define OBBCPG_CPG_MODEL_H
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

/* How many updates fall inside the step from t to t + h (s): < 0 refused (msg written). */
static long long cpg_model_due(const ModelState *s, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    return cpg_updates_due(&s->model.cpg, s->start_time, s->model.period, t, h, msg, MODEL_MESSAGE_MAX);
}

/* The updates of the step from t to t + h with per-neuron r in force, then publish. */
static ModelStatus cpg_model_step(ModelState *s, const CpgTopology *t, double time, double h, const long long *r,
                                  char msg[MODEL_MESSAGE_MAX]) {
    if (cpg_do_step(&s->model.cpg, t, s->start_time, s->model.period, time, h, r, msg, MODEL_MESSAGE_MAX) < 0)
        return MODEL_DISCARD;
    publish(s);
    return MODEL_OK;
}
#endif
