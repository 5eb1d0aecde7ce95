/* MujocoHexapod: the hexapod of models/mujoco_hexapod.xml in MuJoCo (docs/physics.md); the
 * semantics of obbcpg.core.mujoco_body.MujocoBody (what the Python flavour runs) in C against
 * the mujoco wheel's libmujoco, the same operations in the same order. Knows nothing of FMI.
 *
 * The MJCF is compiled into the binary (model_data.h) and compiled by MuJoCo once per
 * instance (the workspace: mjModel and mjData). The instance's state is ModelInternal:
 * MuJoCo's integration state (MJ_STATE_SIG) and what MujocoBody keeps besides; every step
 * sets it into the workspace's mjData, runs the physics steps and reads it back, so that
 * get/set and serialisation of an FMU state need nothing of the workspace. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "model.h"
#include "model_data.h"
#include "numfmt.h"
#include "stability.h"

#define N_LEGS 6
/* The muscles of one leg, in the MJCF's actuator order per leg. */
enum { PROTRACT, RETRACT, LIFT, DEPRESS, N_MUSCLES };
static const char *const LEGS[N_LEGS] = {"L1", "L2", "L3", "R1", "R2", "R3"};
static const char *const MUSCLES[N_MUSCLES] = {"protract", "retract", "lift", "depress"};
/* A communication step is a whole number of physics steps within this relative tolerance
 * (core.legs.STEP_TOLERANCE); also the tolerance on t being the model's time. */
#define STEP_TOLERANCE 1e-9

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
    mjModel *m;
    mjData *d;
    mjOption option;              /* the MJCF's options, before the parameters */
    int actuator[N_LEGS][N_MUSCLES];
    int yaw_qpos[N_LEGS], lift_qpos[N_LEGS];
    int quat_qpos;                /* qpos address of the body's orientation (w, x, y, z) */
    int foot_geom[N_LEGS];
    int torso_body, torso_geom, floor_geom;
};

static int find(const mjModel *m, int type, const char *prefix, const char *leg, char msg[MODEL_MESSAGE_MAX]) {
    char name[64];
    snprintf(name, sizeof name, leg ? "%s_%s" : "%s", prefix, leg);
    int id = mj_name2id(m, type, name);
    if (id < 0) snprintf(msg, MODEL_MESSAGE_MAX, "%s has no %s", MJ_MJCF_FILE, name);
    return id;
}

void model_workspace_free(ModelWorkspace *w) {
    if (!w) return;
    if (w->d) mj_deleteData(w->d);
    if (w->m) mj_deleteModel(w->m);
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
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    char error[MODEL_MESSAGE_MAX - 64] = "";
    if (mj_addBufferVFS(&vfs, MJ_MJCF_FILE, MJ_MJCF, (int)(sizeof MJ_MJCF - 1)) == 0)
        w->m = mj_loadXML(MJ_MJCF_FILE, &vfs, error, (int)sizeof error);
    mj_deleteVFS(&vfs);
    if (!w->m) {
        snprintf(msg, MODEL_MESSAGE_MAX, "MuJoCo cannot load %s: %s", MJ_MJCF_FILE, error[0] ? error : "?");
        model_workspace_free(w);
        return NULL;
    }
    const mjModel *m = w->m;
    if (mj_stateSize(m, MJ_STATE_SIG) != MJ_STATE_SIZE || m->nu != N_LEGS * N_MUSCLES) {
        snprintf(msg, MODEL_MESSAGE_MAX, "%s gives %d state values and %d actuators, not %d and %d", MJ_MJCF_FILE,
                 mj_stateSize(m, MJ_STATE_SIG), m->nu, MJ_STATE_SIZE, N_LEGS * N_MUSCLES);
        model_workspace_free(w);
        return NULL;
    }
    w->option = m->opt;
    int ok = 1;
    for (int leg = 0; leg < N_LEGS && ok; leg++) {
        for (int k = 0; k < N_MUSCLES && ok; k++)
            ok = (w->actuator[leg][k] = find(m, mjOBJ_ACTUATOR, MUSCLES[k], LEGS[leg], msg)) >= 0;
        int yaw = ok ? find(m, mjOBJ_JOINT, "yaw", LEGS[leg], msg) : -1;
        int lift = yaw >= 0 ? find(m, mjOBJ_JOINT, "lift", LEGS[leg], msg) : -1;
        ok = lift >= 0 && (w->foot_geom[leg] = find(m, mjOBJ_GEOM, "foot", LEGS[leg], msg)) >= 0;
        if (ok) { w->yaw_qpos[leg] = m->jnt_qposadr[yaw]; w->lift_qpos[leg] = m->jnt_qposadr[lift]; }
    }
    int root = ok ? find(m, mjOBJ_JOINT, "root", NULL, msg) : -1;
    ok = root >= 0 && m->jnt_type[root] == mjJNT_FREE;
    if (ok) w->quat_qpos = m->jnt_qposadr[root] + 3;
    ok = ok && (w->torso_body = find(m, mjOBJ_BODY, "torso", NULL, msg)) >= 0 &&
         (w->torso_geom = find(m, mjOBJ_GEOM, "torso", NULL, msg)) >= 0 &&
         (w->floor_geom = find(m, mjOBJ_GEOM, "floor", NULL, msg)) >= 0;
    if (ok && !(w->d = mj_makeData(m))) { snprintf(msg, MODEL_MESSAGE_MAX, "out of memory"); ok = 0; }
    if (!ok) { model_workspace_free(w); return NULL; }
    return w;
}

/* Foot contacts, their horizontal points and the body's contact with the floor, in MuJoCo's
 * contact order (MujocoBody._touching); false when more foot contacts than the margin takes. */
static bool touching(const ModelWorkspace *w, bool down[N_LEGS], double points[N_LEGS][2], int *n_points,
                     bool *body) {
    const mjData *d = w->d;
    *n_points = 0;
    *body = false;
    for (int leg = 0; leg < N_LEGS; leg++) down[leg] = false;
    for (int c = 0; c < d->ncon; c++) {
        const mjContact *con = &d->contact[c];
        int g1 = con->geom[0], g2 = con->geom[1];
        int other = g1 == w->floor_geom ? g2 : g2 == w->floor_geom ? g1 : -1;
        if (other < 0) continue;
        int leg = 0;
        while (leg < N_LEGS && w->foot_geom[leg] != other) leg++;
        if (leg < N_LEGS) {
            if (*n_points == N_LEGS) return false;
            down[leg] = true;
            points[*n_points][0] = con->pos[0];
            points[*n_points][1] = con->pos[1];
            ++*n_points;
        } else if (other == w->torso_geom) {
            *body = true;
        }
    }
    return true;
}

/* MujocoBody._euler: (roll, pitch, yaw) in rad, Z-Y-X Euler angles of the body's quaternion. */
static void euler(const ModelWorkspace *w, double out[3]) {
    const double *q = w->d->qpos + w->quat_qpos; /* w, x, y, z */
    out[0] = atan2(2.0 * (q[0] * q[1] + q[2] * q[3]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
    out[1] = asin(fmax(-1.0, fmin(1.0, 2.0 * (q[0] * q[2] - q[3] * q[1]))));
    out[2] = atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

/* The outputs (MujocoBody.outputs) from the workspace's mjData after mj_fwdPosition. */
static void publish(ModelState *s, const ModelWorkspace *w, const bool down[N_LEGS], const double points[][2],
                    int n_points, bool body) {
    const mjData *d = w->d;
    double *out = s->values.real;
    const double *com = d->subtree_com + 3 * w->torso_body;
    for (int leg = 0; leg < N_LEGS; leg++) {
        out[VR_CONTACT[leg]] = down[leg] ? 1.0 : 0.0;
        out[VR_ANGLE[leg]] = d->qpos[w->yaw_qpos[leg]];
        out[VR_LIFT[leg]] = d->qpos[w->lift_qpos[leg]];
        for (int i = 0; i < 3; i++) out[VR_FOOT[i][leg]] = d->geom_xpos[3 * w->foot_geom[leg] + i];
    }
    out[VR_body_x] = com[0];
    out[VR_body_y] = com[1];
    out[VR_body_z] = com[2];
    double angles[3];
    euler(w, angles);
    out[VR_roll] = angles[0];
    out[VR_pitch] = angles[1];
    out[VR_yaw] = angles[2];
    if (n_points) {
        out[VR_stability_margin] = stability_support_margin(points, n_points, com[0], com[1]);
    } else { /* no foot down: minus the distance to the nearest foot */
        double nearest = INFINITY;
        for (int leg = 0; leg < N_LEGS; leg++) {
            const double *f = d->geom_xpos + 3 * w->foot_geom[leg];
            nearest = fmin(nearest, hypot(f[0] - com[0], f[1] - com[1]));
        }
        out[VR_stability_margin] = -nearest;
    }
    out[VR_body_position] = s->model.distance;
    out[VR_body_velocity] = s->model.steps ? s->model.advance / s->model.h : 0.0;
    out[VR_energy] = s->model.energy;
    out[VR_body_contact] = body ? 1.0 : 0.0;
}

/* PhysicsOptions: the parameters checked, with the messages of the Python core. */
static bool check_parameters(const ModelState *s, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE];
    const double step = s->values.real[VR_physics_step], tolerance = s->values.real[VR_solver_tolerance];
    const double friction = s->values.real[VR_friction];
    const int iterations = s->values.integer[VR_solver_iterations];
    if (!(isfinite(step) && step > 0.0))
        snprintf(msg, MODEL_MESSAGE_MAX, "physics_step = %s: must be a finite number of seconds > 0",
                 numfmt_repr(text, step));
    else if (iterations < 1)
        snprintf(msg, MODEL_MESSAGE_MAX, "solver_iterations = %d: must be an integer >= 1", iterations);
    else if (!(isfinite(tolerance) && tolerance >= 0.0))
        snprintf(msg, MODEL_MESSAGE_MAX, "solver_tolerance = %s: must be a finite number >= 0",
                 numfmt_repr(text, tolerance));
    else if (!(isfinite(friction) && friction > 0.0))
        snprintf(msg, MODEL_MESSAGE_MAX, "friction = %s: must be a finite number > 0", numfmt_repr(text, friction));
    else
        return true;
    return false;
}

/* The parameters into the workspace's model (the MJCF's values for everything else). */
static void apply_parameters(const ModelState *s, ModelWorkspace *w) {
    mjModel *m = w->m;
    m->opt = w->option;
    m->opt.timestep = s->values.real[VR_physics_step];
    m->opt.iterations = s->values.integer[VR_solver_iterations];
    m->opt.tolerance = s->values.real[VR_solver_tolerance];
    for (int g = 0; g < m->ngeom; g++) /* every geom: a contact takes the larger of two */
        m->geom_friction[3 * g] = s->values.real[VR_friction];
}

/* Outputs of the state just computed in the workspace (false: more foot contacts than feet). */
static bool finish(ModelState *s, const ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    bool down[N_LEGS], body;
    double points[N_LEGS][2];
    int n_points;
    if (!touching(w, down, points, &n_points, &body)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "more than one contact per foot with the floor: not a hexapod of %s",
                 MJ_MJCF_FILE);
        return false;
    }
    publish(s, w, down, points, n_points, body);
    return true;
}

bool model_start(ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE];
    if (!isfinite(s->start_time)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "start_time = %s: must be a finite number of seconds",
                 numfmt_repr(text, s->start_time));
        return false;
    }
    if (!check_parameters(s, msg)) return false;
    apply_parameters(s, w);
    mj_resetData(w->m, w->d);
    mj_fwdPosition(w->m, w->d);
    mj_getState(w->m, w->d, s->model.physics, MJ_STATE_SIG);
    s->model.steps = 0;
    s->model.energy = 0.0;
    s->model.distance = s->model.advance = s->model.h = 0.0;
    s->model.xy[0] = w->d->subtree_com[3 * w->torso_body];
    s->model.xy[1] = w->d->subtree_com[3 * w->torso_body + 1];
    return finish(s, w, msg);
}

static bool finite_all(const double *x, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return false;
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

/* core.legs.whole_steps: round(h / physics_step), refused unless h is a positive multiple of
 * at most MODEL_MAX_WORK_PER_STEP physics steps (fmi.plant.PlantSlave.advance). */
static bool whole_steps(double h, double dt, long long *n, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE], step[NUMFMT_SIZE], tolerance[NUMFMT_SIZE];
    if (!isfinite(h) || h <= 0) {
        snprintf(msg, MODEL_MESSAGE_MAX, "communication step h = %s s: must be finite and > 0", numfmt_repr(text, h));
        return false;
    }
    double q = h / dt, steps;
    if (!(q <= MODEL_MAX_WORK_PER_STEP + 0.5)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "communication step h = %s s needs %g physics steps of physics_step = %s s; "
                 "at most %d per step", numfmt_repr(text, h), q, numfmt_repr(step, dt), MODEL_MAX_WORK_PER_STEP);
        return false;
    }
    steps = nearbyint(q); /* Python's round(): halves to even */
    if (steps < 1 || fabs(steps * dt - h) > STEP_TOLERANCE * h) {
        snprintf(msg, MODEL_MESSAGE_MAX,
                 "communication step h = %s s: not a multiple of physics_step = %s s (within a relative %s)",
                 numfmt_repr(text, h), numfmt_repr(step, dt), numfmt_repr(tolerance, STEP_TOLERANCE));
        return false;
    }
    *n = (long long)steps;
    return true;
}

ModelStatus model_step(ModelState *s, ModelWorkspace *w, double t, double h, char msg[MODEL_MESSAGE_MAX]) {
    char at[NUMFMT_SIZE], now[NUMFMT_SIZE];
    if (!check_parameters(s, msg)) return MODEL_DISCARD;
    const double dt = s->values.real[VR_physics_step];
    const double model_time = s->start_time + (double)s->model.steps * dt;
    long long n;
    if (!whole_steps(h, dt, &n, msg)) return MODEL_DISCARD;
    if (!(fabs(t - model_time) <= STEP_TOLERANCE * fmax(fabs(t), h))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "t = %s s: the model is at t = %s s (restore a state to go back)",
                 numfmt_repr(at, t), numfmt_repr(now, model_time));
        return MODEL_DISCARD;
    }
    if (!check_commands(s, t, msg)) return MODEL_DISCARD;
    mjModel *m = w->m;
    mjData *d = w->d;
    apply_parameters(s, w);
    mj_setState(m, d, s->model.physics, MJ_STATE_SIG);
    for (int leg = 0; leg < N_LEGS; leg++) {
        const double flexor = s->values.real[VR_FLEXOR[leg]], extensor = s->values.real[VR_EXTENSOR[leg]];
        d->ctrl[w->actuator[leg][PROTRACT]] = flexor;
        d->ctrl[w->actuator[leg][LIFT]] = flexor;
        d->ctrl[w->actuator[leg][RETRACT]] = extensor;
        d->ctrl[w->actuator[leg][DEPRESS]] = extensor;
    }
    /* MuJoCo's own checks (a number not finite or beyond mjMAXVAL in qpos, qvel, qacc or ctrl):
     * it would reset the body to its start and go on; the FMU refuses the step instead */
    static const int BAD[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_BADCTRL};
    static const char *const BAD_NAMES[] = {"position", "velocity", "acceleration", "control"};
    int bad_before[4];
    for (int i = 0; i < 4; i++) bad_before[i] = d->warning[BAD[i]].number;
    double energy = s->model.energy;
    for (long long k = 0; k < n; k++) {
        mj_step(m, d);
        double power = 0.0; /* summed left to right in actuator order, as the Python core */
        for (int i = 0; i < m->nu; i++) power += fabs(d->actuator_force[i] * d->actuator_velocity[i]);
        energy += dt * power;
    }
    for (int i = 0; i < 4; i++)
        if (d->warning[BAD[i]].number != bad_before[i]) {
            snprintf(msg, MODEL_MESSAGE_MAX, "MuJoCo found a bad %s (not finite or beyond %g) in the step from t = %s s",
                     BAD_NAMES[i], mjMAXVAL, numfmt_repr(at, t));
            return MODEL_DISCARD;
        }
    mj_fwdPosition(m, d);
    ModelState next = *s;
    mj_getState(m, d, next.model.physics, MJ_STATE_SIG);
    if (!finite_all(next.model.physics, MJ_STATE_SIZE) || !isfinite(energy)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "the physics diverged in the step from t = %s s (a non-finite state)",
                 numfmt_repr(at, t));
        return MODEL_DISCARD;
    }
    next.model.energy = energy;
    next.model.steps += n;
    const double x1 = d->subtree_com[3 * w->torso_body], y1 = d->subtree_com[3 * w->torso_body + 1];
    double angles[3];
    euler(w, angles); /* along the heading at the step's end */
    next.model.advance = (x1 - s->model.xy[0]) * cos(angles[2]) + (y1 - s->model.xy[1]) * sin(angles[2]);
    next.model.distance = s->model.distance + next.model.advance;
    next.model.xy[0] = x1;
    next.model.xy[1] = y1;
    next.model.h = h;
    if (!finish(&next, w, msg)) return MODEL_DISCARD;
    *s = next;
    return MODEL_OK;
}

/* No output echoes a parameter: after a refused initialisation the outputs keep their starts. */
void model_show_requested(ModelState *s) { (void)s; }

/* The state's physics into the workspace's mjData with the parameters, positions computed. */
static void load(const ModelState *s, ModelWorkspace *w) {
    apply_parameters(s, w);
    mj_setState(w->m, w->d, s->model.physics, MJ_STATE_SIG);
    mj_fwdPosition(w->m, w->d);
}

/* A restored state: the parameters valid, MuJoCo's state finite within mjMAXVAL, the
 * counters and sums in their ranges, the physics steps those of the instance's time, at
 * most one contact per foot. */
bool model_check_state(const ModelState *s, ModelWorkspace *w, char msg[MODEL_MESSAGE_MAX]) {
    char text[NUMFMT_SIZE], other[NUMFMT_SIZE];
    if (!check_parameters(s, msg)) return false;
    for (int i = 0; i < MJ_STATE_SIZE; i++)
        if (!(fabs(s->model.physics[i]) <= mjMAXVAL)) {
            snprintf(msg, MODEL_MESSAGE_MAX, "physics[%d] = %s: MuJoCo's state must be finite, within %g", i,
                     numfmt_repr(text, s->model.physics[i]), mjMAXVAL);
            return false;
        }
    const ModelInternal *x = &s->model;
    if (x->steps < 0 || !(x->energy >= 0.0 && isfinite(x->energy)) || !isfinite(x->distance) ||
        !isfinite(x->advance) || !isfinite(x->xy[0]) || !isfinite(x->xy[1]) || !(x->h >= 0.0 && isfinite(x->h)) ||
        (x->steps > 0 && !(x->h > 0.0))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "corrupt MuJoCo body state (steps %lld, energy %s, h %s)", x->steps,
                 numfmt_repr(text, x->energy), numfmt_repr(other, x->h));
        return false;
    }
    const double dt = s->values.real[VR_physics_step], now = s->start_time + (double)x->steps * dt;
    if (!(fabs(now - s->time) <= MODEL_TIME_TOLERANCE * fmax(fabs(s->time), MODEL_MAX_WORK_PER_STEP * dt))) {
        snprintf(msg, MODEL_MESSAGE_MAX, "the model is at t = %s s, the instance at t = %s s", numfmt_repr(text, now),
                 numfmt_repr(other, s->time));
        return false;
    }
    bool down[N_LEGS], body;
    double points[N_LEGS][2];
    int n_points;
    load(s, w);
    if (!touching(w, down, points, &n_points, &body)) {
        snprintf(msg, MODEL_MESSAGE_MAX, "more than one contact per foot with the floor: not a state of %s", MJ_MJCF_FILE);
        return false;
    }
    return true;
}

/* The outputs of the state (model_check_state has found at most one contact per foot). */
void model_publish(ModelState *s, ModelWorkspace *w) {
    char msg[MODEL_MESSAGE_MAX];
    load(s, w);
    finish(s, w, msg);
}
