/* MujocoHexapod: the hexapod of models/mujoco_hexapod.xml in MuJoCo (docs/physics.md); the
 * semantics of obbcpg.core.mujoco_body.MujocoBody (what the Python flavour runs) over
 * models/mujoco_body.c, against the mujoco wheel's libmujoco. Knows nothing of FMI.
 *
 * The MJCF is compiled into the binary (model_data.h) and compiled by MuJoCo once per
 * instance (the workspace: the MujocoBody's mjModel and mjData). The instance's state is
 * ModelInternal: MuJoCo's integration state (MJ_STATE_SIG) and the body's motion, so that
 * get/set and serialisation of an FMU state need nothing of the workspace. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "model_data.h"
#include "mujoco_body.h"
#include "numfmt.h"

#define N_LEGS MUJOCO_LEGS
static const int VR_FLEXOR[N_LEGS] = {VR_flexor_L1, VR_flexor_L2, VR_flexor_L3,
                                      VR_flexor_R1, VR_flexor_R2, VR_flexor_R3};
static const int VR_EXTENSOR[N_LEGS] = {VR_extensor_L1, VR_extensor_L2, VR_extensor_L3,
                                        VR_extensor_R1, VR_extensor_R2, VR_extensor_R3};
static const int VR_CONTACT[N_LEGS] = {VR_contact_L1, VR_contact_L2, VR_contact_L3,
                                       VR_contact_R1, VR_contact_R2, VR_contact_R3};
static const int VR_ANGLE[N_LEGS] = {VR_angle_L1, VR_angle_L2, VR_angle_L3, VR_angle_R1, VR_angle_R2, VR_angle_R3};
static const int VR_LIFT[N_LEGS] = {VR_lift_L1, VR_lift_L2, VR_lift_L3, VR_lift_R1, VR_lift_R2, VR_lift_R3};
static const int VR_FOOT[3][N_LEGS] = {
    {VR_foot_x_L1, VR_foot_x_L2, VR_foot_x_L3, VR_foot_x_R1, VR_foot_x_R2, VR_foot_x_R3},
    {VR_foot_y_L1, VR_foot_y_L2, VR_foot_y_L3, VR_foot_y_R1, VR_foot_y_R2, VR_foot_y_R3},
    {VR_foot_z_L1, VR_foot_z_L2, VR_foot_z_L3, VR_foot_z_R1, VR_foot_z_R2, VR_foot_z_R3}};

struct ModelWorkspace {
    MujocoBody body;
};

void model_workspace_free(ModelWorkspace *w) {
    if (!w) return;
    mujoco_body_unload(&w->body);
    free(w);
}

ModelWorkspace *model_workspace_new(char msg[MODEL_MESSAGE_MAX]) {
    if (mj_version() != MJ_VERSION) {
        snprintf(msg, MODEL_MESSAGE_MAX, "the MuJoCo library beside the binary is %s, built against %d",
                 mj_versionString(), MJ_VERSION);
        return NULL;
    }
    ModelWorkspace *w = calloc(1, sizeof *w);
    if (!w) { snprintf(msg, MODEL_MESSAGE_MAX, "out of memory"); return NULL; }
    if (mujoco_body_load(&w->body, MJ_MJCF_FILE, MJ_MJCF, (int)(sizeof MJ_MJCF - 1), MJ_STATE_SIG, MJ_STATE_SIZE, msg,
                         MODEL_MESSAGE_MAX)) {
        model_workspace_free(w);
        return NULL;
    }
    return w;
}

/* The parameters of s->values. */
static MujocoOptions options(const ModelState *s) {
    MujocoOptions o = {s->values.real[VR_physics_step], s->values.integer[VR_solver_iterations],
                       s->values.real[VR_solver_tolerance], s->values.real[VR_friction]};
    return o;
}

/* The outputs (MujocoBody.outputs) of a reading and the motion. */
static void publish(ModelState *s, const MujocoReading *r) {
    double *out = s->values.real;
    for (int leg = 0; leg < N_LEGS; leg++) {
        out[VR_CONTACT[leg]] = r->down[leg] ? 1.0 : 0.0;
        out[VR_ANGLE[leg]] = r->angle[leg];
        out[VR_LIFT[leg]] = r->lift[leg];
        for (int i = 0; i < 3; i++) out[VR_FOOT[i][leg]] = r->foot[i][leg];
    }
    out[VR_body_x] = r->com[0];
    out[VR_body_y] = r->com[1];
    out[VR_body_z] = r->com[2];
    out[VR_roll] = r->euler[0];
    out[VR_pitch] = r->euler[1];
    out[VR_yaw] = r->euler[2];
    out[VR_stability_margin] = r->stability_margin;
    out[VR_body_position] = s->model.motion.distance;
    out[VR_body_velocity] = s->model.motion.steps ? s->model.motion.advance / s->model.motion.h : 0.0;
    out[VR_energy] = s->model.motion.energy;
    out[VR_body_contact] = r->body_contact ? 1.0 : 0.0;
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE];
    if (!isfinite(s->start_time)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "start_time = %s: must be a finite number of seconds",
                 numfmt_repr(text, s->start_time));
        return false;
    }
    const MujocoOptions o = options(s);
    MujocoReading r;
    if (mujoco_check_options(&o, msg, MODEL_MESSAGE_MAX) ||
        mujoco_body_start(&w->body, &o, s->model.physics, &s->model.motion, &r, msg, MODEL_MESSAGE_MAX))
        return false;
    publish(s, &r);
    return true;
}

/* core.legs.command_values: the first bad command (flexors, then extensors) named with t. */
static bool check_commands(const ModelState *s, double t, char msg[MODEL_MESSAGE_MAX]) {
    char value[NUMFMT_SIZE], at[NUMFMT_SIZE];
    for (int k = 0; k < 2 * N_LEGS; k++) {
        int vr = k < N_LEGS ? VR_FLEXOR[k] : VR_EXTENSOR[k - N_LEGS];
        double u = s->values.real[vr];
        if (!isfinite(u))
            snprintf(msg, MODEL_MESSAGE_MAX, "%s = %s at t = %s s: a muscle command must be finite, in [0, 1]",
                     MODEL_VARIABLES[vr].name, numfmt_repr(value, u), numfmt_repr(at, t));
        else if (!(0.0 <= u && u <= 1.0))
            snprintf(msg, MODEL_MESSAGE_MAX, "%s = %s at t = %s s: a muscle command must lie in [0, 1] (no saturation)",
                     MODEL_VARIABLES[vr].name, numfmt_repr(value, u), numfmt_repr(at, t));
        else
            continue;
        return false;
    }
    return true;
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    char at[NUMFMT_SIZE], now[NUMFMT_SIZE];
    const MujocoOptions o = options(s);
    if (mujoco_check_options(&o, msg, MODEL_MESSAGE_MAX)) return MODEL_DISCARD;
    const double dt = o.step;
    const double model_time = s->start_time + (double)s->model.motion.steps * dt;
    long long n;
    if (mujoco_whole_steps(h, dt, o.iterations, MODEL_MAX_WORK_PER_STEP, &n, msg, MODEL_MESSAGE_MAX)) return MODEL_DISCARD;
    if (!(fabs(t - model_time) <= MUJOCO_STEP_TOLERANCE * fmax(fabs(t), h))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "t = %s s: the model is at t = %s s (restore a state to go back)",
                 numfmt_repr(at, t), numfmt_repr(now, model_time));
        return MODEL_DISCARD;
    }
    if (!check_commands(s, t, msg)) return MODEL_DISCARD;
    double flexor[N_LEGS], extensor[N_LEGS];
    for (int leg = 0; leg < N_LEGS; leg++) {
        flexor[leg] = s->values.real[VR_FLEXOR[leg]];
        extensor[leg] = s->values.real[VR_EXTENSOR[leg]];
    }
    ModelState next = *s;
    MujocoReading r;
    if (mujoco_body_step(&w->body, &o, flexor, extensor, n, t, h, s->model.physics, &s->model.motion,
                         next.model.physics, &next.model.motion, &r, msg, MODEL_MESSAGE_MAX))
        return MODEL_DISCARD;
    publish(&next, &r);
    *s = next;
    return MODEL_OK;
}

/* No output echoes a parameter: after a refused initialisation the outputs keep their starts. */
void model_show_requested(ModelState *s) { (void)s; }

/* A restored state: the parameters valid, the body's state (mujoco_body_check), the physics
 * steps those of the instance's time, at most one contact per foot. */
bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE], other[NUMFMT_SIZE];
    const MujocoOptions o = options(s);
    if (mujoco_check_options(&o, msg, MODEL_MESSAGE_MAX) ||
        mujoco_body_check(&w->body, s->model.physics, &s->model.motion, msg, MODEL_MESSAGE_MAX))
        return false;
    const double dt = o.step, now = s->start_time + (double)s->model.motion.steps * dt;
    if (!(fabs(now - s->time) <= MODEL_TIME_TOLERANCE * fmax(fabs(s->time), MODEL_MAX_WORK_PER_STEP * dt))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "the model is at t = %s s, the instance at t = %s s", numfmt_repr(text, now),
                 numfmt_repr(other, s->time));
        return false;
    }
    return !mujoco_body_check_contacts(&w->body, &o, s->model.physics, msg, MODEL_MESSAGE_MAX);
}

/* The outputs of the state (model_check_state has found at most one contact per foot). */
void model_publish(ModelState *s, ModelWorkspace *w) {
    const MujocoOptions o = options(s);
    MujocoReading r;
    mujoco_body_read(&w->body, &o, s->model.physics, &r);
    publish(s, &r);
}
