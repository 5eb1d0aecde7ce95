/* The hexapod of models/mujoco_hexapod.xml in MuJoCo (docs/physics.md): the semantics of
 * obbcpg.core.mujoco_body.MujocoBody in C against the mujoco wheel's libmujoco, the same
 * operations in the same order. Knows nothing of FMI.
 *
 * A MujocoBody is the engine: the MJCF compiled by MuJoCo (mjModel, mjData) and the ids of
 * the hexapod's parts in it. What determines the future is the caller's plain data: MuJoCo's
 * integration state (`physics`, state_size numbers of signature sig) and a MujocoMotion;
 * every call sets them into the engine's mjData and reads them back, so that copying them
 * copies the body. Functions that can refuse return 0 on success and -1 with one line in msg
 * (size bytes), worded as the Python core's; a refused call changes none of the caller's data.
 */
#ifndef OBBCPG_MUJOCO_BODY_H
#define OBBCPG_MUJOCO_BODY_H

#include <stdbool.h>
#include <stddef.h>

#include <mujoco/mujoco.h>

#define MUJOCO_LEGS 6 /* L1 L2 L3 R1 R2 R3 */
/* A communication step is a whole number of physics steps within this relative tolerance
 * (core.legs.STEP_TOLERANCE); also the tolerance on t being the model's time. */
#define MUJOCO_STEP_TOLERANCE 1e-9
/* core.mujoco_body's limits: the longest physics step (s, half the contacts' time constant),
 * the friction range (MuJoCo's mjMINMU to the most that holds the body up) and the most work
 * (physics steps x solver iterations) of one step (core.timing.MAX_WORK_PER_STEP). */
#define MUJOCO_MAX_PHYSICS_STEP 0.001
#define MUJOCO_MAX_FRICTION 5.0
#define MUJOCO_MAX_WORK 100000
/* The muscles of one leg, in the MJCF's actuator order per leg. */
enum { MUJOCO_PROTRACT, MUJOCO_RETRACT, MUJOCO_LIFT, MUJOCO_DEPRESS, MUJOCO_MUSCLES };

typedef struct {
    mjModel *m;
    mjData *d;
    mjOption option;              /* the MJCF's options, before the parameters */
    const char *file;             /* the MJCF's name, for messages (not owned) */
    int sig, state_size;          /* mj_getState's signature, its number of values */
    int actuator[MUJOCO_LEGS][MUJOCO_MUSCLES];
    int yaw_qpos[MUJOCO_LEGS], lift_qpos[MUJOCO_LEGS];
    int quat_qpos;                /* qpos address of the body's orientation (w, x, y, z) */
    int foot_geom[MUJOCO_LEGS];
    int torso_body, torso_geom, floor_geom;
} MujocoBody;

/* PhysicsOptions: the parameters of the physics. */
typedef struct {
    double step;      /* s, physics_step */
    int iterations;   /* solver_iterations */
    double tolerance; /* solver_tolerance */
    double friction;  /* friction of every geom (a contact takes the larger of two) */
} MujocoOptions;

/* What MujocoBody keeps besides MuJoCo's integration state; plain data. */
typedef struct {
    long long steps; /* physics steps since the start time */
    double energy;   /* J, spent by the muscles since the start */
    double distance; /* m, walked forward (body_position) */
    double advance;  /* m, forward displacement over the last communication step */
    double xy[2];    /* m, (x, y) of the centre of mass at the last step's end */
    double h;        /* s, the last communication step (0 before the first) */
} MujocoMotion;

/* MujocoBody.outputs but those of the motion (body_position, body_velocity, energy). */
typedef struct {
    bool down[MUJOCO_LEGS];                 /* foot contact with the floor */
    double angle[MUJOCO_LEGS];              /* rad, yaw joint */
    double lift[MUJOCO_LEGS];               /* rad, lift joint */
    double foot[3][MUJOCO_LEGS];            /* m, x, y, z of each foot */
    double com[3];                          /* m, the torso subtree's centre of mass */
    double euler[3];                        /* rad, roll, pitch, yaw */
    double stability_margin;                /* m */
    bool body_contact;                      /* the torso touches the floor */
} MujocoReading;

/* Compile the MJCF text mjcf[length] (named file, which must outlive b) into b and find the hexapod's parts;
 * refused unless it has state_size values of signature sig and four muscles per leg. */
int mujoco_body_load(MujocoBody *b, const char *file, const char *mjcf, int length, int sig, int state_size,
                     char *msg, size_t size);
/* Frees what mujoco_body_load made (also after a refused load of a zeroed b). */
void mujoco_body_unload(MujocoBody *b);

/* PhysicsOptions' checks, with the Python core's messages. */
int mujoco_check_options(const MujocoOptions *o, char *msg, size_t size);

/* core.legs.whole_steps: round(h / dt), refused unless h is a positive multiple of dt of at
 * most max_steps physics steps whose work (steps x iterations) is at most MUJOCO_MAX_WORK. */
int mujoco_whole_steps(double h, double dt, int iterations, int max_steps, long long *n, char *msg, size_t size);

/* The body at its start (MujocoBody.reset): physics, motion and reading from the MJCF. */
int mujoco_body_start(MujocoBody *b, const MujocoOptions *o, double *physics, MujocoMotion *motion,
                      MujocoReading *r, char *msg, size_t size);

/* n physics steps of h = n * o->step from t (s) with the muscles' commands (flexor: protract
 * and lift, extensor: retract and depress) from physics and motion into next_physics,
 * next_motion and r; refused when MuJoCo finds a bad number or the result is not finite. */
int mujoco_body_step(MujocoBody *b, const MujocoOptions *o, const double flexor[MUJOCO_LEGS],
                     const double extensor[MUJOCO_LEGS], long long n, double t, double h, const double *physics,
                     const MujocoMotion *motion, double *next_physics, MujocoMotion *next_motion, MujocoReading *r,
                     char *msg, size_t size);

/* Is (physics, motion) a state of the body? Physics finite within mjMAXVAL, the motion's
 * counters and sums in their ranges. */
int mujoco_body_check(const MujocoBody *b, const double *physics, const MujocoMotion *motion, char *msg, size_t size);

/* At most one contact per foot with the floor in physics (a checked state). */
int mujoco_body_check_contacts(MujocoBody *b, const MujocoOptions *o, const double *physics, char *msg, size_t size);

/* The reading of a state mujoco_body_check_contacts has accepted. */
void mujoco_body_read(MujocoBody *b, const MujocoOptions *o, const double *physics, MujocoReading *r);

#endif
