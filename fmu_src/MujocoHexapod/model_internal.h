/* The state of the MujocoHexapod model (obbcpg.core.mujoco_body.MujocoBody.get_state):
 * MuJoCo's whole integration state and what the model adds to it; plain data of fixed size
 * (MJ_STATE_SIZE, of the MJCF, is model_config.h's). MuJoCo's mjModel and mjData are the
 * instance's workspace (model.c: a MujocoBody), set from this state at every step, so an FMU state is a
 * copy of this struct. */
#ifndef OBBCPG_MODEL_INTERNAL_H
#define OBBCPG_MODEL_INTERNAL_H
#define MODEL_HAS_WORKSPACE
#include "mujoco_body.h"
typedef struct {
    double physics[MJ_STATE_SIZE]; /* mj_getState(MJ_STATE_SIG): time, qpos, qvel, act, ctrl, ... */
    MujocoMotion motion;           /* steps, energy, distance, advance, xy, h */
} ModelInternal;
#endif
