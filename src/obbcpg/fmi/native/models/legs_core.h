/* Six one-joint insect legs and a body in C: exactly the model of obbcpg's LegModel
 * (docs/legs.md): parameter checks, zero-order-hold discretisation by the same matrix
 * exponential (scaling and squaring of a 19-term Taylor series), and steps with the latch,
 * the joint stops and the body computed in the same order of floating-point operations.
 *
 * Knows nothing of FMI. The whole state is a LegState, plain data without pointers (an FMU
 * state is a memcpy of it). Functions that can refuse return 0 on success and -1 on error
 * with a one-line message in msg (size bytes, may be NULL), worded as the Python core's;
 * a refused call changes nothing.
 *
 * Build with -ffp-contract=off (and no -ffast-math).
 */
#ifndef OBBCPG_LEGS_CORE_H
#define OBBCPG_LEGS_CORE_H

#include <stddef.h>

#define LEGS_N 6           /* legs, in LEGS order: L1 L2 L3 R1 R2 R3 */
#define LEGS_N_PARAMS 17   /* parameters, in LEGS_PARAM_NAMES order (models/legs.toml, legs.UNITS) */
#define LEGS_N_COMMANDS 12 /* flexor_<leg> x 6, then extensor_<leg> x 6 (legs.COMMANDS) */
#define LEGS_N_OUTPUTS 15  /* angle_<leg> x 6, contact_<leg> x 6, body_velocity, body_position, stability_margin */
/* legs_core.c's tables come from obbcpg.core.legs (codegen.legs_tables: legs_tables.h, which
 * also checks these sizes): the names below, the parameter checks, LEGS_STEP_TOLERANCE (the
 * relative tolerance on "the communication step is a whole number of internal steps") and
 * LEGS_MAX_LENGTH (the largest magnitude of a length parameter, m). */

/* Names, units, outputs and commands in their fixed order. */
extern const char *const LEGS_NAMES[LEGS_N];
extern const char *const LEGS_PARAM_NAMES[LEGS_N_PARAMS];
extern const char *const LEGS_PARAM_UNITS[LEGS_N_PARAMS];
extern const char *const LEGS_COMMAND_NAMES[LEGS_N_COMMANDS];
extern const char *const LEGS_OUTPUT_NAMES[LEGS_N_OUTPUTS];

/* legs.LegParams, SI units; the field order is LEGS_PARAM_NAMES. */
typedef struct {
    double leg_length;               /* m */
    double inertia;                  /* kg.m2 */
    double damping;                  /* N.m.s/rad */
    double stiffness;                /* N.m/rad */
    double neutral_angle;            /* rad */
    double angle_min;                /* rad */
    double angle_max;                /* rad */
    double protractor_torque;        /* N.m */
    double retractor_torque;         /* N.m */
    double activation_time_constant; /* s */
    double command_threshold;        /* 1 */
    double internal_step;            /* s */
    double hip_x_front;              /* m, body frame: x forward, y left, origin between the middle hips */
    double hip_x_middle;             /* m */
    double hip_x_hind;               /* m */
    double hip_y;                    /* m, every hip's distance from the body axis */
    double com_x;                    /* m, the centre of mass (com_x, 0) */
} LegParams;

typedef struct {
    LegParams params;
    double start_time;              /* s */
    long long steps;                /* internal steps taken since start_time */
    double phi[4][4];               /* x' = phi x + gamma [u_f, u_e, 1] (discretise) */
    double gamma[4][3];
    double x[4][LEGS_N];            /* [flexor activation, extensor activation, angle (rad), rate (rad/s)] x legs */
    unsigned char stance[LEGS_N];   /* latched phase, 1 = foot down */
    unsigned char command_on[2][LEGS_N]; /* [flexor, extensor] above threshold at the last step */
    double body_position;           /* m */
} LegState;

/* legs.check_parameter of parameter `index` (LEGS_PARAM_NAMES order): finite, > 0 if physical,
 * a length at most LEGS_MAX_LENGTH in magnitude. */
int legs_check_parameter(int index, double value, char *msg, size_t size);

/* LegParams.__post_init__: every parameter, then angle_min < neutral_angle < angle_max,
 * then hip_x_hind < hip_x_middle < hip_x_front, then every rate of the linear system times
 * internal_step finite (legs.RATES), named. */
int legs_check_params(const LegParams *p, char *msg, size_t size);

/* Parameters from / into an array in LEGS_PARAM_NAMES order (no check). */
void legs_params_from_array(LegParams *p, const double values[LEGS_N_PARAMS]);
void legs_params_to_array(const LegParams *p, double values[LEGS_N_PARAMS]);

/* legs._expm of the n x n (n <= 7) row-major matrix a into out (may not alias a). */
void legs_expm(int n, const double *a, double *out);

/* legs.discretise: the exact zero-order-hold step of one free leg over internal_step. */
void legs_discretise(const LegParams *p, double phi[4][4], double gamma[4][3]);

/* LegModel(params, start_time): checks the parameters (as LegParams does) and start_time,
 * then standing: feet down, angles neutral, muscles relaxed, no command on; refused when
 * the discretised model or the start's outputs are not finite. */
int legs_init(LegState *s, const LegParams *p, double start_time, char *msg, size_t size);

/* LegModel.time: start_time + steps * internal_step (s). */
double legs_time(const LegState *s);

/* LegModel.body_velocity: mean over stance legs of -L cos(phi) w (m/s); 0 with no foot down. */
double legs_body_velocity(const LegState *s);

/* stability.stability_margin (m): the signed distance of the centre of mass to the support
 * polygon of the feet with stance[leg] set, at hip angles angle[leg] (rad, LEGS order);
 * > 0 statically stable. Same operations in the same order as the Python. */
double legs_stability_margin(const LegParams *p, const double angle[LEGS_N], const unsigned char stance[LEGS_N]);

/* LegModel.outputs() in LEGS_OUTPUT_NAMES order. */
void legs_outputs(const LegState *s, double out[LEGS_N_OUTPUTS]);

/* LegModel.internal_steps: round(h / internal_step), refused unless h is a positive multiple. */
int legs_internal_steps(const LegState *s, double h, long long *n, char *msg, size_t size);

/* LegModel.step(t, h, commands): t must be the model time, h a multiple of internal_step,
 * commands (LEGS_COMMAND_NAMES order) finite and in [0, 1]; refused with the state kept,
 * also when the result would not be finite (a state variable, body velocity, position or
 * stability margin). out (may be NULL) receives legs_outputs of the new state. */
int legs_step(LegState *s, double t, double h, const double commands[LEGS_N_COMMANDS], double out[LEGS_N_OUTPUTS],
              char *msg, size_t size);

/* Is s a state of a leg model? Valid parameters, its discretisation, a step count in
 * 0..2^53, flags 0 or 1, angles within the limits, everything finite. */
int legs_check_state(const LegState *s, char *msg, size_t size);

#endif
