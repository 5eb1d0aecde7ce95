/* LegDynamics: six muscle-driven one-joint legs and a no-slip body (docs/legs.md); the
 * semantics of fmu_src/LegDynamics/LegDynamics.py over legs_core. Knows nothing of FMI. */
#include <string.h>

#include "model.h"
#include "model_data.h"

static void publish(ModelState *s) {
    double out[LEGS_N_OUTPUTS];
    legs_outputs(&s->model.legs, out);
    for (int i = 0; i < LEGS_N_OUTPUTS; i++) s->values.real[LEG_VR_OUTPUTS[i]] = out[i];
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    double values[LEGS_N_PARAMS];
    for (int i = 0; i < LEGS_N_PARAMS; i++) values[i] = s->values.real[LEG_VR_PARAMS[i]];
    LegParams p;
    legs_params_from_array(&p, values);
    LegState fresh;
    if (legs_init(&fresh, &p, s->start_time, msg, MODEL_MESSAGE_MAX)) return false;
    s->model.legs = fresh;
    publish(s);
    return true;
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    double commands[LEGS_N_COMMANDS];
    for (int i = 0; i < LEGS_N_COMMANDS; i++) commands[i] = s->values.real[LEG_VR_COMMANDS[i]];
    if (legs_step(&s->model.legs, t, h, commands, msg, MODEL_MESSAGE_MAX)) return MODEL_DISCARD;
    publish(s);
    return MODEL_OK;
}
