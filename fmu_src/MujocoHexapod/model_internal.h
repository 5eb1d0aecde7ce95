/* The state of the MujocoHexapod model (obbcpg.core.mujoco_body.MujocoBody.get_state):
 * MuJoCo's whole integration state and what the model adds to it; plain data of fixed size
 * (MJ_STATE_SIZE, of the MJCF, is model_config.h's). MuJoCo's mjModel and mjData are the
 * instance's workspace (model.c), set from this state at every step, so an FMU state is a
 * copy of this struct. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#define MODEL_HAS_WORKSPACE
typedef struct {
    double physics[MJ_STATE_SIZE]; /* mj_getState(MJ_STATE_SIG): time, qpos, qvel, act, ctrl, ... */
    long long steps;               /* physics steps since the start time */
    double energy;                 /* J, spent by the muscles since the start */
    double distance;               /* m, walked forward (body_position) */
    double advance;                /* m, forward displacement over the last communication step */
    double xy[2];                  /* m, (x, y) of the centre of mass at the last step's end */
    double h;                      /* s, the last communication step (0 before the first) */
} ModelInternal;
#endif
