/* The hexapod of mujoco_body.h in MuJoCo; every function names the Python it ports
 * (obbcpg.core.mujoco_body). */
#include "mujoco_body.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fail.h"
#include "numfmt.h"
#include "stability.h"

static const char *const LEGS[MUJOCO_LEGS] = {"L1", "L2", "L3", "R1", "R2", "R3"};
static const char *const MUSCLES[MUJOCO_MUSCLES] = {"protract", "retract", "lift", "depress"};

static int find(const mjModel *m, int type, const char *prefix, const char *leg, const char *file, char *msg,
                size_t size) {
    char name[64];
    snprintf(name, sizeof name, leg ? "%s_%s" : "%s", prefix, leg);
    int id = mj_name2id(m, type, name);
    if (id < 0) fail(msg, size, "%s has no %s", file, name);
    return id;
}

/* MuJoCo's warnings: the step's own checks (the warning counters) turn those that matter into the
 * step's message; MuJoCo's default would print each and append it to MUJOCO_LOG.TXT in the working
 * folder (following a link planted there). The handler is one for the whole process (the library is
 * shared with the host's other users of MuJoCo), so it is ours only inside the calls below (the
 * public functions at the end), and the one found before is back when they return: no pointer into
 * this binary outlives the call, whether or not the host frees its instances before unloading it. */
static void no_log_file(const char *message) { (void)message; }

static void unload(MujocoBody *b) {
    if (b->d) mj_deleteData(b->d);
    if (b->m) mj_deleteModel(b->m);
    b->d = NULL;
    b->m = NULL;
}

static int load_body(MujocoBody *b, const char *file, const char *mjcf, int length, int sig, int state_size,
                     char *msg, size_t size) {
    memset(b, 0, sizeof *b);
    b->file = file;
    b->sig = sig;
    b->state_size = state_size;
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    char error[448] = ""; /* leaves room in msg for the words around it */
    if (mj_addBufferVFS(&vfs, file, mjcf, length) == 0)
        b->m = mj_loadXML(file, &vfs, error, (int)sizeof error);
    mj_deleteVFS(&vfs);
    if (!b->m) return fail(msg, size, "MuJoCo cannot load %s: %s", file, error[0] ? error : "?");
    const mjModel *m = b->m;
    if (mj_stateSize(m, sig) != state_size || m->nu != MUJOCO_LEGS * MUJOCO_MUSCLES) {
        fail(msg, size, "%s gives %d state values and %d actuators, not %d and %d", file, (int)mj_stateSize(m, sig),
             (int)m->nu, state_size, MUJOCO_LEGS * MUJOCO_MUSCLES);
        unload(b);
        return -1;
    }
    b->option = m->opt;
    int ok = 1;
    for (int leg = 0; leg < MUJOCO_LEGS && ok; leg++) {
        for (int k = 0; k < MUJOCO_MUSCLES && ok; k++)
            ok = (b->actuator[leg][k] = find(m, mjOBJ_ACTUATOR, MUSCLES[k], LEGS[leg], file, msg, size)) >= 0;
        int yaw = ok ? find(m, mjOBJ_JOINT, "yaw", LEGS[leg], file, msg, size) : -1;
        int lift = yaw >= 0 ? find(m, mjOBJ_JOINT, "lift", LEGS[leg], file, msg, size) : -1;
        ok = lift >= 0 && (b->foot_geom[leg] = find(m, mjOBJ_GEOM, "foot", LEGS[leg], file, msg, size)) >= 0;
        if (ok) { b->yaw_qpos[leg] = m->jnt_qposadr[yaw]; b->lift_qpos[leg] = m->jnt_qposadr[lift]; }
    }
    int root = ok ? find(m, mjOBJ_JOINT, "root", NULL, file, msg, size) : -1;
    ok = root >= 0 && m->jnt_type[root] == mjJNT_FREE;
    if (ok) b->quat_qpos = m->jnt_qposadr[root] + 3;
    ok = ok && (b->torso_body = find(m, mjOBJ_BODY, "torso", NULL, file, msg, size)) >= 0 &&
         (b->torso_geom = find(m, mjOBJ_GEOM, "torso", NULL, file, msg, size)) >= 0 &&
         (b->floor_geom = find(m, mjOBJ_GEOM, "floor", NULL, file, msg, size)) >= 0;
    if (ok && !(b->d = mj_makeData(m))) { fail(msg, size, "out of memory"); ok = 0; }
    if (!ok) { unload(b); return -1; }
    return 0;
}

/* Foot contacts, their horizontal points and the body's contact with the floor, in MuJoCo's
 * contact order (MujocoBody._touching); false when more foot contacts than the margin takes. */
static bool touching(const MujocoBody *b, bool down[MUJOCO_LEGS], double points[MUJOCO_LEGS][2], int *n_points,
                     bool *body) {
    const mjData *d = b->d;
    *n_points = 0;
    *body = false;
    for (int leg = 0; leg < MUJOCO_LEGS; leg++) down[leg] = false;
    for (int c = 0; c < d->ncon; c++) {
        const mjContact *con = &d->contact[c];
        int g1 = con->geom[0], g2 = con->geom[1];
        int other = g1 == b->floor_geom ? g2 : g2 == b->floor_geom ? g1 : -1;
        if (other < 0) continue;
        int leg = 0;
        while (leg < MUJOCO_LEGS && b->foot_geom[leg] != other) leg++;
        if (leg < MUJOCO_LEGS) {
            if (*n_points == MUJOCO_LEGS) return false;
            down[leg] = true;
            points[*n_points][0] = con->pos[0];
            points[*n_points][1] = con->pos[1];
            ++*n_points;
        } else if (other == b->torso_geom) {
            *body = true;
        }
    }
    return true;
}

/* MujocoBody._euler: (roll, pitch, yaw) in rad, Z-Y-X Euler angles of the body's quaternion. */
static void euler(const MujocoBody *b, double out[3]) {
    const double *q = b->d->qpos + b->quat_qpos; /* w, x, y, z */
    out[0] = atan2(2.0 * (q[0] * q[1] + q[2] * q[3]), 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
    out[1] = asin(fmax(-1.0, fmin(1.0, 2.0 * (q[0] * q[2] - q[3] * q[1]))));
    out[2] = atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

/* The reading (MujocoBody.outputs) from the engine's mjData after mj_fwdPosition. */
static void reading(const MujocoBody *b, const bool down[MUJOCO_LEGS], const double points[][2], int n_points,
                    bool body, MujocoReading *r) {
    const mjData *d = b->d;
    const double *com = d->subtree_com + 3 * b->torso_body;
    for (int leg = 0; leg < MUJOCO_LEGS; leg++) {
        r->down[leg] = down[leg];
        r->angle[leg] = d->qpos[b->yaw_qpos[leg]];
        r->lift[leg] = d->qpos[b->lift_qpos[leg]];
        for (int i = 0; i < 3; i++) r->foot[i][leg] = d->geom_xpos[3 * b->foot_geom[leg] + i];
    }
    for (int i = 0; i < 3; i++) r->com[i] = com[i];
    euler(b, r->euler);
    if (n_points) {
        r->stability_margin = stability_support_margin(points, n_points, com[0], com[1]);
    } else { /* no foot down: minus the distance to the nearest foot */
        double nearest = INFINITY;
        for (int leg = 0; leg < MUJOCO_LEGS; leg++) {
            const double *f = d->geom_xpos + 3 * b->foot_geom[leg];
            nearest = fmin(nearest, hypot(f[0] - com[0], f[1] - com[1]));
        }
        r->stability_margin = -nearest;
    }
    r->body_contact = body;
}

int mujoco_check_options(const MujocoOptions *o, char *msg, size_t size) {
    char text[NUMFMT_SIZE], limit[NUMFMT_SIZE], least[NUMFMT_SIZE];
    if (!(isfinite(o->step) && o->step > 0.0))
        return fail(msg, size, "physics_step = %s: must be a finite number of seconds > 0", numfmt_repr(text, o->step));
    if (o->step > MUJOCO_MAX_PHYSICS_STEP)
        return fail(msg, size, "physics_step = %s: at most %s s (half the contacts' time constant; MuJoCo is "
                    "unstable past it)", numfmt_repr(text, o->step), numfmt_repr(limit, MUJOCO_MAX_PHYSICS_STEP));
    if (o->iterations < 1)
        return fail(msg, size, "solver_iterations = %d: must be an integer >= 1", o->iterations);
    if (o->iterations > MUJOCO_MAX_WORK)
        return fail(msg, size, "solver_iterations = %d: at most %d (the work one step may do)", o->iterations,
                    MUJOCO_MAX_WORK);
    if (!(isfinite(o->tolerance) && o->tolerance >= 0.0))
        return fail(msg, size, "solver_tolerance = %s: must be a finite number >= 0", numfmt_repr(text, o->tolerance));
    if (!(isfinite(o->friction) && o->friction > 0.0))
        return fail(msg, size, "friction = %s: must be a finite number > 0", numfmt_repr(text, o->friction));
    if (!(mjMINMU <= o->friction && o->friction <= MUJOCO_MAX_FRICTION))
        return fail(msg, size, "friction = %s: must lie in [%s, %s] (MuJoCo is unstable outside)",
                    numfmt_repr(text, o->friction), numfmt_repr(least, mjMINMU),
                    numfmt_repr(limit, MUJOCO_MAX_FRICTION));
    return 0;
}

/* The options into the engine's model (the MJCF's values for everything else). */
static void apply_options(MujocoBody *b, const MujocoOptions *o) {
    mjModel *m = b->m;
    m->opt = b->option;
    m->opt.timestep = o->step;
    m->opt.iterations = o->iterations;
    m->opt.tolerance = o->tolerance;
    for (int g = 0; g < m->ngeom; g++) /* every geom: a contact takes the larger of two */
        m->geom_friction[3 * g] = o->friction;
}

/* The reading of the state just computed in the engine (-1: more foot contacts than feet). */
static int finish(const MujocoBody *b, MujocoReading *r, char *msg, size_t size) {
    bool down[MUJOCO_LEGS], body;
    double points[MUJOCO_LEGS][2];
    int n_points;
    if (!touching(b, down, points, &n_points, &body))
        return fail(msg, size, "more than one contact per foot with the floor: not a hexapod of %s", b->file);
    reading(b, down, points, n_points, body, r);
    return 0;
}

static int start_body(MujocoBody *b, const MujocoOptions *o, double *physics, MujocoMotion *motion,
                      MujocoReading *r, char *msg, size_t size) {
    apply_options(b, o);
    mj_resetData(b->m, b->d);
    mj_fwdPosition(b->m, b->d);
    mj_getState(b->m, b->d, physics, b->sig);
    motion->steps = 0;
    motion->energy = 0.0;
    motion->distance = motion->advance = motion->h = 0.0;
    motion->xy[0] = b->d->subtree_com[3 * b->torso_body];
    motion->xy[1] = b->d->subtree_com[3 * b->torso_body + 1];
    return finish(b, r, msg, size);
}

static bool finite_all(const double *x, int n) {
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i])) return false;
    return true;
}

int mujoco_whole_steps(double h, double dt, int iterations, int max_steps, long long *n, char *msg, size_t size) {
    char text[NUMFMT_SIZE], step[NUMFMT_SIZE], tolerance[NUMFMT_SIZE];
    if (!isfinite(h) || h <= 0)
        return fail(msg, size, "communication step h = %s s: must be finite and > 0", numfmt_repr(text, h));
    double q = h / dt, steps;
    if (!(q <= max_steps + 0.5))
        return fail(msg, size, "communication step h = %s s needs %g physics steps of physics_step = %s s; "
                    "at most %d per step", numfmt_repr(text, h), q, numfmt_repr(step, dt), max_steps);
    steps = nearbyint(q); /* Python's round(): halves to even */
    if (steps < 1 || fabs(steps * dt - h) > MUJOCO_STEP_TOLERANCE * h)
        return fail(msg, size, "communication step h = %s s: not a multiple of physics_step = %s s (within a relative %s)",
                    numfmt_repr(text, h), numfmt_repr(step, dt), numfmt_repr(tolerance, MUJOCO_STEP_TOLERANCE));
    if (steps * iterations > MUJOCO_MAX_WORK)
        return fail(msg, size, "communication step h = %s s needs %g physics steps x solver iterations "
                    "(physics_step = %s s, solver_iterations = %d); at most %d per step", numfmt_repr(text, h),
                    steps * iterations, numfmt_repr(step, dt), iterations, MUJOCO_MAX_WORK);
    *n = (long long)steps;
    return 0;
}

static int step_body(MujocoBody *b, const MujocoOptions *o, const double flexor[MUJOCO_LEGS],
                     const double extensor[MUJOCO_LEGS], long long n, double t, double h, const double *physics,
                     const MujocoMotion *motion, double *next_physics, MujocoMotion *next_motion, MujocoReading *r,
                     char *msg, size_t size) {
    char at[NUMFMT_SIZE];
    const double dt = o->step;
    mjModel *m = b->m;
    mjData *d = b->d;
    apply_options(b, o);
    mj_setState(m, d, physics, b->sig);
    for (int leg = 0; leg < MUJOCO_LEGS; leg++) {
        d->ctrl[b->actuator[leg][MUJOCO_PROTRACT]] = flexor[leg];
        d->ctrl[b->actuator[leg][MUJOCO_LIFT]] = flexor[leg];
        d->ctrl[b->actuator[leg][MUJOCO_RETRACT]] = extensor[leg];
        d->ctrl[b->actuator[leg][MUJOCO_DEPRESS]] = extensor[leg];
    }
    /* MuJoCo's own checks (a number not finite or beyond mjMAXVAL in qpos, qvel, qacc or ctrl):
     * it would reset the body to its start and go on; the body refuses the step instead */
    static const int BAD[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_BADCTRL};
    static const char *const BAD_NAMES[] = {"position", "velocity", "acceleration", "control"};
    int bad_before[4];
    for (int i = 0; i < 4; i++) bad_before[i] = d->warning[BAD[i]].number;
    double energy = motion->energy;
    for (long long k = 0; k < n; k++) {
        mj_step(m, d);
        double power = 0.0; /* summed left to right in actuator order, as the Python core */
        for (int i = 0; i < m->nu; i++) power += fabs(d->actuator_force[i] * d->actuator_velocity[i]);
        energy += dt * power;
    }
    for (int i = 0; i < 4; i++)
        if (d->warning[BAD[i]].number != bad_before[i])
            return fail(msg, size, "MuJoCo found a bad %s (not finite or beyond %g) in the step from t = %s s",
                        BAD_NAMES[i], mjMAXVAL, numfmt_repr(at, t));
    mj_fwdPosition(m, d);
    mj_getState(m, d, next_physics, b->sig);
    if (!finite_all(next_physics, b->state_size) || !isfinite(energy))
        return fail(msg, size, "the physics diverged in the step from t = %s s (a non-finite state)",
                    numfmt_repr(at, t));
    *next_motion = *motion;
    next_motion->energy = energy;
    next_motion->steps += n;
    const double x1 = d->subtree_com[3 * b->torso_body], y1 = d->subtree_com[3 * b->torso_body + 1];
    double angles[3];
    euler(b, angles); /* along the heading at the step's end */
    next_motion->advance = (x1 - motion->xy[0]) * cos(angles[2]) + (y1 - motion->xy[1]) * sin(angles[2]);
    next_motion->distance = motion->distance + next_motion->advance;
    next_motion->xy[0] = x1;
    next_motion->xy[1] = y1;
    next_motion->h = h;
    return finish(b, r, msg, size);
}

/* The state's physics into the engine's mjData with the options, positions computed. */
static void load(MujocoBody *b, const MujocoOptions *o, const double *physics) {
    apply_options(b, o);
    mj_setState(b->m, b->d, physics, b->sig);
    mj_fwdPosition(b->m, b->d);
}

int mujoco_body_check(const MujocoBody *b, const double *physics, const MujocoMotion *x, char *msg, size_t size) {
    char text[NUMFMT_SIZE], other[NUMFMT_SIZE];
    for (int i = 0; i < b->state_size; i++)
        if (!(fabs(physics[i]) <= mjMAXVAL))
            return fail(msg, size, "physics[%d] = %s: MuJoCo's state must be finite, within %g", i,
                        numfmt_repr(text, physics[i]), mjMAXVAL);
    if (x->steps < 0 || !(x->energy >= 0.0 && isfinite(x->energy)) || !isfinite(x->distance) ||
        !isfinite(x->advance) || !isfinite(x->xy[0]) || !isfinite(x->xy[1]) || !(x->h >= 0.0 && isfinite(x->h)) ||
        (x->steps > 0 && !(x->h > 0.0)))
        return fail(msg, size, "corrupt MuJoCo body state (steps %lld, energy %s, h %s)", x->steps,
                    numfmt_repr(text, x->energy), numfmt_repr(other, x->h));
    return 0;
}

static int check_contacts(MujocoBody *b, const MujocoOptions *o, const double *physics, char *msg, size_t size) {
    bool down[MUJOCO_LEGS], body;
    double points[MUJOCO_LEGS][2];
    int n_points;
    load(b, o, physics);
    if (!touching(b, down, points, &n_points, &body))
        return fail(msg, size, "more than one contact per foot with the floor: not a state of %s", b->file);
    return 0;
}

static void read_body(MujocoBody *b, const MujocoOptions *o, const double *physics, MujocoReading *r) {
    char msg[64];
    load(b, o, physics);
    finish(b, r, msg, sizeof msg);
}

/* The public calls: each with MuJoCo's warning handler ours for its duration only (above). */
#define QUIETLY(call)                                                  \
    void (*const before)(const char *) = mju_user_warning;             \
    mju_user_warning = no_log_file;                                    \
    call;                                                              \
    mju_user_warning = before

void mujoco_body_unload(MujocoBody *b) { QUIETLY(unload(b)); }

int mujoco_body_load(MujocoBody *b, const char *file, const char *mjcf, int length, int sig, int state_size,
                     char *msg, size_t size) {
    int result;
    QUIETLY(result = load_body(b, file, mjcf, length, sig, state_size, msg, size));
    return result;
}

int mujoco_body_start(MujocoBody *b, const MujocoOptions *o, double *physics, MujocoMotion *motion,
                      MujocoReading *r, char *msg, size_t size) {
    int result;
    QUIETLY(result = start_body(b, o, physics, motion, r, msg, size));
    return result;
}

int mujoco_body_step(MujocoBody *b, const MujocoOptions *o, const double flexor[MUJOCO_LEGS],
                     const double extensor[MUJOCO_LEGS], long long n, double t, double h, const double *physics,
                     const MujocoMotion *motion, double *next_physics, MujocoMotion *next_motion, MujocoReading *r,
                     char *msg, size_t size) {
    int result;
    QUIETLY(result = step_body(b, o, flexor, extensor, n, t, h, physics, motion, next_physics, next_motion, r, msg,
                               size));
    return result;
}

int mujoco_body_check_contacts(MujocoBody *b, const MujocoOptions *o, const double *physics, char *msg, size_t size) {
    int result;
    QUIETLY(result = check_contacts(b, o, physics, msg, size));
    return result;
}

void mujoco_body_read(MujocoBody *b, const MujocoOptions *o, const double *physics, MujocoReading *r) {
    QUIETLY(read_body(b, o, physics, r));
}
