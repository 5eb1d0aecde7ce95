/* LegDynamics: six muscle-driven one-joint legs and a no-slip body (docs/legs.md); the
 * semantics of fmu_src/LegDynamics/LegDynamics.py over legs_core. Knows nothing of FMI. */
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "model_data.h"
#include "numfmt.h"

static void show(ModelState *s, const double out[LEGS_N_OUTPUTS]) {
    for (int i = 0; i < LEGS_N_OUTPUTS; i++) s->values.real[LEG_VR_OUTPUTS[i]] = out[i];
}

static void publish(ModelState *s) {
    double out[LEGS_N_OUTPUTS];
    legs_outputs(&s->model.legs, out);
    show(s, out);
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
    char text[NUMFMT_SIZE], step[NUMFMT_SIZE];
    double dt = s->model.legs.params.internal_step, steps = h / dt;
    if (!(steps <= MODEL_MAX_WORK_PER_STEP + 0.5)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "communication step h = %s s needs %g internal steps of internal_step = %s s; "
                 "at most %d per step", numfmt_repr(text, h), steps, numfmt_repr(step, dt), MODEL_MAX_WORK_PER_STEP);
        return MODEL_DISCARD;
    }
    double commands[LEGS_N_COMMANDS];
    for (int i = 0; i < LEGS_N_COMMANDS; i++) commands[i] = s->values.real[LEG_VR_COMMANDS[i]];
    double out[LEGS_N_OUTPUTS];
    if (legs_step(&s->model.legs, t, h, commands, out, msg, MODEL_MESSAGE_MAX)) return MODEL_DISCARD;
    show(s, out);
    return MODEL_OK;
}

void model_show_requested(ModelState *s) { (void)s; } /* no output echoes a parameter */

/* The core's checks, and the glue's: the parameters in force are the parameter values, the
 * start time and the step count the instance's. */
bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    const LegState *legs = &s->model.legs;
    double values[LEGS_N_PARAMS], now = legs_time(legs);
    legs_params_to_array(&legs->params, values);
    for (int i = 0; i < LEGS_N_PARAMS; i++)
        if (memcmp(&values[i], &s->values.real[LEG_VR_PARAMS[i]], sizeof values[i]) != 0) {
            snprintf(msg, MODEL_MESSAGE_MAX, "%s in force is not the parameter's", LEGS_PARAM_NAMES[i]);
            return false;
        }
    if (legs_check_state(legs, msg, MODEL_MESSAGE_MAX)) return false;
    if (memcmp(&legs->start_time, &s->start_time, sizeof legs->start_time) != 0 ||
        !(fabs(now - s->time) <= MODEL_TIME_TOLERANCE * fmax(fabs(s->time), MODEL_MAX_WORK_PER_STEP * legs->params.internal_step))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "the model is at t = %g s, the instance at t = %g s", now, s->time);
        return false;
    }
    return true;
}

void model_publish(ModelState *s, ModelWorkspace *w) { (void)w; publish(s); }
