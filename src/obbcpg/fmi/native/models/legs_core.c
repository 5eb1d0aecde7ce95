/* The six-leg model of legs_core.h; every function names the Python it ports (obbcpg legs). */
#include "legs_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fail.h"
#include "legs_tables.h" /* generated from obbcpg.core.legs: names, units, checks, tolerances */
#include "numfmt.h"
#include "stability.h"

/* no fused multiply-add: each operation rounds once, as numpy's do (gcc: -ffp-contract=off) */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

void legs_params_from_array(LegParams *p, const double v[LEGS_N_PARAMS])
{
    for (int i = 0; i < LEGS_N_PARAMS; i++)
        *(double *)((char *)p + PARAM_OFFSET[i]) = v[i];
}

void legs_params_to_array(const LegParams *p, double v[LEGS_N_PARAMS])
{
    for (int i = 0; i < LEGS_N_PARAMS; i++)
        v[i] = *(const double *)((const char *)p + PARAM_OFFSET[i]);
}

int legs_check_parameter(int index, double value, char *msg, size_t size)
{
    char text[NUMFMT_SIZE];
    const char *name;
    if (index < 0 || index >= LEGS_N_PARAMS)
        return fail(msg, size, "unknown leg parameter number %d (0..%d)", index, LEGS_N_PARAMS - 1);
    name = LEGS_PARAM_NAMES[index];
    numfmt_repr(text, value);
    if (!isfinite(value))
        return fail(msg, size, "%s = %s: must be finite", name, text);
    if (POSITIVE[index] && value <= 0)
        return fail(msg, size, "%s = %s: a physical parameter must be > 0 (%s)", name, text, LEGS_PARAM_UNITS[index]);
    if (index == COMMAND_THRESHOLD && !(0 < value && value < 1))
        return fail(msg, size, "%s = %s: must lie strictly between 0 and 1", name, text);
    if (LENGTH[index] && !(fabs(value) <= LEGS_MAX_LENGTH))
        return fail(msg, size, "%s = %s: a length must be at most 1e+150 m in magnitude", name, text);
    return 0;
}

/* The rates of the leg's linear system times internal_step (legs.RATES): each finite, else
 * the leg model is not; named by the parameters that make it. */
static int check_rates(const LegParams *p, char *msg, size_t size)
{
    const double J = p->inertia, dt = p->internal_step;
    const struct { const char *what; double value; } rates[] = {
        {"1 / activation_time_constant", 1 / p->activation_time_constant * dt},
        {"protractor_torque / inertia", p->protractor_torque / J * dt},
        {"retractor_torque / inertia", p->retractor_torque / J * dt},
        {"stiffness / inertia", p->stiffness / J * dt},
        {"damping / inertia", p->damping / J * dt},
        {"stiffness * neutral_angle / inertia", p->stiffness * p->neutral_angle / J * dt}};
    char value[NUMFMT_SIZE];
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; i++)
        if (!isfinite(rates[i].value))
            return fail(msg, size, "%s * internal_step = %s: the leg model is not finite with these parameters",
                        rates[i].what, numfmt_repr(value, rates[i].value));
    return 0;
}

int legs_check_params(const LegParams *p, char *msg, size_t size)
{
    double v[LEGS_N_PARAMS];
    char lo[NUMFMT_SIZE], mid[NUMFMT_SIZE], hi[NUMFMT_SIZE];
    int i;
    legs_params_to_array(p, v);
    for (i = 0; i < LEGS_N_PARAMS; i++)
        if (legs_check_parameter(i, v[i], msg, size))
            return -1;
    if (!(p->angle_min < p->neutral_angle && p->neutral_angle < p->angle_max))
        return fail(msg, size,
                    "angle_min = %s, neutral_angle = %s, angle_max = %s: need angle_min < neutral_angle < angle_max (rad)",
                    numfmt_repr(lo, p->angle_min), numfmt_repr(mid, p->neutral_angle), numfmt_repr(hi, p->angle_max));
    if (!(p->hip_x_hind < p->hip_x_middle && p->hip_x_middle < p->hip_x_front))
        return fail(msg, size,
                    "hip_x_hind = %s, hip_x_middle = %s, hip_x_front = %s: need hip_x_hind < hip_x_middle < hip_x_front (m)",
                    numfmt_repr(lo, p->hip_x_hind), numfmt_repr(mid, p->hip_x_middle), numfmt_repr(hi, p->hip_x_front));
    return check_rates(p, msg, size);
}

/* c = a @ b for n x n row-major matrices: each entry sum_k a[i][k] b[k][j], k ascending */
static void matmul(int n, const double *a, const double *b, double *c)
{
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double sum = 0.0;
            for (k = 0; k < n; k++)
                sum += a[i * n + k] * b[k * n + j];
            c[i * n + j] = sum;
        }
}

void legs_expm(int n, const double *a, double *out)
{
    double scaled[49], term[49], product[49], result[49];
    double norm = 0.0, divisor;
    int i, j, order, squarings = 0;
    /* np.linalg.norm(matrix, 1): the largest column sum of absolute values, rows added in order */
    for (j = 0; j < n; j++) {
        double column = 0.0;
        for (i = 0; i < n; i++)
            column += fabs(a[i * n + j]);
        if (column > norm || j == 0)
            norm = column;
    }
    if (norm > 0.25) {
        squarings = (int)ceil(log2(norm / 0.25));
        if (squarings < 0)
            squarings = 0;
    }
    divisor = ldexp(1.0, squarings); /* 2.0 ** squarings */
    for (i = 0; i < n * n; i++) {
        scaled[i] = a[i] / divisor;
        term[i] = result[i] = (i / n == i % n) ? 1.0 : 0.0;
    }
    for (order = 1; order < 20; order++) {
        matmul(n, term, scaled, product); /* term = term @ scaled / order */
        for (i = 0; i < n * n; i++) {
            term[i] = product[i] / (double)order;
            result[i] = result[i] + term[i];
        }
    }
    for (j = 0; j < squarings; j++) {
        matmul(n, result, result, product);
        memcpy(result, product, sizeof(double) * (size_t)(n * n));
    }
    memcpy(out, result, sizeof(double) * (size_t)(n * n));
}

void legs_discretise(const LegParams *p, double phi[4][4], double gamma[4][3])
{
    double A[7][7], step[7][7];
    double tau = p->activation_time_constant, J = p->inertia;
    int i, j;
    memset(A, 0, sizeof A);
    A[0][0] = A[1][1] = -1 / tau;
    A[0][4] = A[1][5] = 1 / tau;
    A[2][3] = 1.0;
    A[3][0] = p->protractor_torque / J;
    A[3][1] = -p->retractor_torque / J;
    A[3][2] = -p->stiffness / J;
    A[3][3] = -p->damping / J;
    A[3][6] = p->stiffness * p->neutral_angle / J;
    for (i = 0; i < 7; i++)
        for (j = 0; j < 7; j++)
            A[i][j] = A[i][j] * p->internal_step;
    legs_expm(7, &A[0][0], &step[0][0]);
    for (i = 0; i < 4; i++) {
        for (j = 0; j < 4; j++)
            phi[i][j] = step[i][j];
        for (j = 0; j < 3; j++)
            gamma[i][j] = step[i][4 + j];
    }
}

static int all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

/* LegModel._check_finite: every state variable, then the body's outputs (computed into out),
 * finite; else one line naming the first that is not, `when` ("at the start", "in the
 * state", or NULL: "after the step from t = <t> s"; formatted only then). */
static int check_finite(const LegState *s, const char *when, double t, double out[LEGS_N_OUTPUTS], char *msg,
                        size_t size)
{
    char text[NUMFMT_SIZE], at[NUMFMT_SIZE], after[64];
    const char *what = NULL, *leg_name = NULL;
    double value = 0.0;
    int i, leg;
    for (i = 0; i < 4 && !what; i++)
        for (leg = 0; leg < LEGS_N && !what; leg++)
            if (!isfinite(s->x[i][leg])) {
                what = LEGS_STATE_NAMES[i];
                leg_name = LEGS_NAMES[leg];
                value = s->x[i][leg];
            }
    if (!what) {
        legs_outputs(s, out);
        for (i = 2 * LEGS_N; i < LEGS_N_OUTPUTS && !what; i++)
            if (!isfinite(out[i])) {
                what = LEGS_OUTPUT_NAMES[i];
                value = out[i];
            }
    }
    if (!what)
        return 0;
    if (!when) {
        snprintf(after, sizeof after, "after the step from t = %s s", numfmt_repr(at, t));
        when = after;
    }
    if (leg_name)
        return fail(msg, size, "%s of %s = %s %s: the leg model does not stay finite", what, leg_name,
                    numfmt_repr(text, value), when);
    return fail(msg, size, "%s = %s %s: the leg model does not stay finite", what, numfmt_repr(text, value), when);
}

int legs_init(LegState *s, const LegParams *p, double start_time, char *msg, size_t size)
{
    char text[NUMFMT_SIZE];
    int leg;
    if (legs_check_params(p, msg, size))
        return -1;
    if (!isfinite(start_time))
        return fail(msg, size, "start_time = %s: must be a finite number of seconds", numfmt_repr(text, start_time));
    memset(s, 0, sizeof *s);
    s->params = *p;
    s->start_time = start_time;
    s->steps = 0;
    legs_discretise(p, s->phi, s->gamma);
    for (leg = 0; leg < LEGS_N; leg++) {
        s->x[2][leg] = p->neutral_angle;
        s->stance[leg] = 1;
    }
    s->body_position = 0.0;
    if (!all_finite(&s->phi[0][0], 16) || !all_finite(&s->gamma[0][0], 12))
        return fail(msg, size, "internal_step = %s: the leg model discretised over it is not finite",
                    numfmt_repr(text, p->internal_step));
    double out[LEGS_N_OUTPUTS];
    return check_finite(s, "at the start", 0.0, out, msg, size);
}

double legs_time(const LegState *s)
{
    return s->start_time + (double)s->steps * s->params.internal_step;
}

double legs_body_velocity(const LegState *s)
{
    double sum = 0.0, minus_length = -s->params.leg_length;
    int leg, count = 0, first = 1;
    for (leg = 0; leg < LEGS_N; leg++)
        count += s->stance[leg] != 0;
    if (!count)
        return 0.0;
    for (leg = 0; leg < LEGS_N; leg++) {
        if (!s->stance[leg])
            continue;
        /* foot = -L * cos(phi) * w, then np.add.reduce over the stance feet in order */
        double foot = minus_length * cos(s->x[2][leg]) * s->x[3][leg];
        sum = first ? foot : sum + foot;
        first = 0;
    }
    return sum / (double)count;
}

double legs_stability_margin(const LegParams *p, const double angle[LEGS_N], const unsigned char stance[LEGS_N])
{
    BodyGeometry g = {p->leg_length, {p->hip_x_front, p->hip_x_middle, p->hip_x_hind}, p->hip_y, p->com_x};
    return stability_margin(&g, angle, stance);
}

void legs_outputs(const LegState *s, double out[LEGS_N_OUTPUTS])
{
    int leg;
    for (leg = 0; leg < LEGS_N; leg++) {
        out[leg] = s->x[2][leg];
        out[LEGS_N + leg] = s->stance[leg] ? 1.0 : 0.0;
    }
    out[2 * LEGS_N] = legs_body_velocity(s);
    out[2 * LEGS_N + 1] = s->body_position;
    out[2 * LEGS_N + 2] = legs_stability_margin(&s->params, s->x[2], s->stance);
}

int legs_internal_steps(const LegState *s, double h, long long *n, char *msg, size_t size)
{
    char text[NUMFMT_SIZE], step[NUMFMT_SIZE], tolerance[NUMFMT_SIZE];
    double dt = s->params.internal_step, q, steps;
    if (!isfinite(h) || h <= 0)
        return fail(msg, size, "communication step h = %s s: must be finite and > 0", numfmt_repr(text, h));
    q = h / dt;
    if (!(q < 9007199254740992.0)) /* 2^53: round() would no longer be a count of steps */
        return fail(msg, size, "communication step h = %s s: more than 2^53 internal steps of %s s",
                    numfmt_repr(text, h), numfmt_repr(step, dt));
    steps = nearbyint(q); /* Python's round(): halves to even, as the default rounding mode does */
    if (steps < 1 || fabs(steps * dt - h) > LEGS_STEP_TOLERANCE * h)
        return fail(msg, size, "communication step h = %s s: not a multiple of internal_step = %s s (within a relative %s)",
                    numfmt_repr(text, h), numfmt_repr(step, dt), numfmt_repr(tolerance, LEGS_STEP_TOLERANCE));
    *n = (long long)steps;
    return 0;
}

/* legs.command_values: the first bad command (COMMANDS order) is named with t */
static int check_commands(double t, const double u[LEGS_N_COMMANDS], char *msg, size_t size)
{
    char value[NUMFMT_SIZE], at[NUMFMT_SIZE];
    int i;
    for (i = 0; i < LEGS_N_COMMANDS; i++) {
        if (!isfinite(u[i]))
            return fail(msg, size, "%s = %s at t = %s s: a muscle command must be finite, in [0, 1]",
                        LEGS_COMMAND_NAMES[i], numfmt_repr(value, u[i]), numfmt_repr(at, t));
        if (!(0.0 <= u[i] && u[i] <= 1.0))
            return fail(msg, size, "%s = %s at t = %s s: a muscle command must lie in [0, 1] (no saturation)",
                        LEGS_COMMAND_NAMES[i], numfmt_repr(value, u[i]), numfmt_repr(at, t));
    }
    return 0;
}

/* LegModel._latch: swing on a flexor rising edge (also when the extensor rises too), stance
 * on an extensor rising edge alone; no edge: keep the phase */
static void latch(LegState *s, const double u[LEGS_N_COMMANDS])
{
    double threshold = s->params.command_threshold;
    unsigned char on[2][LEGS_N];
    int leg;
    for (leg = 0; leg < LEGS_N; leg++) {
        on[0][leg] = u[leg] > threshold;
        on[1][leg] = u[LEGS_N + leg] > threshold;
    }
    if (memcmp(on, s->command_on, sizeof on) == 0)
        return;
    for (leg = 0; leg < LEGS_N; leg++) {
        if (on[0][leg] && !s->command_on[0][leg])
            s->stance[leg] = 0;
        else if (on[1][leg] && !s->command_on[1][leg])
            s->stance[leg] = 1;
    }
    memcpy(s->command_on, on, sizeof on);
}

int legs_step(LegState *s, double t, double h, const double commands[LEGS_N_COMMANDS], double out[LEGS_N_OUTPUTS],
              char *msg, size_t size)
{
    double outputs[LEGS_N_OUTPUTS], before_x[4][LEGS_N], before_position;
    unsigned char before_flags[3][LEGS_N]; /* stance, command_on: restored with x when the step is refused */
    char at[NUMFMT_SIZE], now[NUMFMT_SIZE];
    double drive[4][LEGS_N], x[4][LEGS_N], next[4][LEGS_N], sines[LEGS_N], share[LEGS_N];
    double model_time = legs_time(s), lowest = s->params.angle_min, highest = s->params.angle_max;
    double position = s->body_position, input[3][LEGS_N];
    long long n, step;
    int i, j, k, leg, count = 0;

    if (legs_internal_steps(s, h, &n, msg, size))
        return -1;
    if (!(fabs(t - model_time) <= LEGS_STEP_TOLERANCE * fmax(fabs(t), h)))
        return fail(msg, size, "t = %s s: the model is at t = %s s (restore a state to go back)", numfmt_repr(at, t),
                    numfmt_repr(now, model_time));
    if (check_commands(t, commands, msg, size))
        return -1;
    /* from here on only a result that is not finite is refused */
    memcpy(before_flags[0], s->stance, sizeof s->stance);
    memcpy(before_flags[1], s->command_on, sizeof s->command_on);
    latch(s, commands);
    for (leg = 0; leg < LEGS_N; leg++) {
        input[0][leg] = commands[leg];
        input[1][leg] = commands[LEGS_N + leg];
        input[2][leg] = 1.0;
    }
    for (i = 0; i < 4; i++) /* drive = gamma @ [u_f; u_e; 1] */
        for (j = 0; j < LEGS_N; j++) {
            double sum = 0.0;
            for (k = 0; k < 3; k++)
                sum += s->gamma[i][k] * input[k][j];
            drive[i][j] = sum;
        }
    for (leg = 0; leg < LEGS_N; leg++)
        count += s->stance[leg] != 0;
    for (leg = 0; leg < LEGS_N; leg++) {
        /* share = stance * (-L / count): -0.0 for a swing leg, as numpy's bool * float gives */
        share[leg] = count ? (double)s->stance[leg] * (-s->params.leg_length / (double)count) : 0.0;
        sines[leg] = count ? sin(s->x[2][leg]) : 0.0;
    }
    memcpy(x, s->x, sizeof x);
    for (step = 0; step < n; step++) {
        double lo = INFINITY, hi = -INFINITY, advance = 0.0;
        for (i = 0; i < 4; i++) /* x = phi @ x; x += drive */
            for (j = 0; j < LEGS_N; j++) {
                double sum = 0.0;
                for (k = 0; k < 4; k++)
                    sum += s->phi[i][k] * x[k][j];
                next[i][j] = sum;
            }
        for (i = 0; i < 4; i++)
            for (j = 0; j < LEGS_N; j++)
                x[i][j] = next[i][j] + drive[i][j];
        for (leg = 0; leg < LEGS_N; leg++) {
            lo = fmin(lo, x[2][leg]);
            hi = fmax(hi, x[2][leg]);
        }
        if (lo < lowest || hi > highest) { /* LegModel._limit: inelastic stops */
            for (leg = 0; leg < LEGS_N; leg++) {
                if (x[2][leg] < lowest) {
                    x[2][leg] = lowest;
                    if (x[3][leg] < 0)
                        x[3][leg] = 0.0;
                } else if (x[2][leg] > highest) {
                    x[2][leg] = highest;
                    if (x[3][leg] > 0)
                        x[3][leg] = 0.0;
                }
            }
        }
        if (count) { /* _advance_body: the dot product of sin(phi(t+dt)) - sin(phi(t)) with share */
            for (leg = 0; leg < LEGS_N; leg++) {
                double sine = sin(x[2][leg]);
                advance = leg ? advance + (sine - sines[leg]) * share[leg] : (sine - sines[leg]) * share[leg];
                sines[leg] = sine;
            }
            position += advance;
        }
    }
    memcpy(before_x, s->x, sizeof x);
    memcpy(s->x, x, sizeof x);
    before_position = s->body_position;
    s->body_position = position;
    if (check_finite(s, NULL, t, outputs, msg, size)) {
        memcpy(s->x, before_x, sizeof x);
        memcpy(s->stance, before_flags[0], sizeof s->stance);
        memcpy(s->command_on, before_flags[1], sizeof s->command_on);
        s->body_position = before_position;
        return -1;
    }
    s->steps += n;
    if (out)
        memcpy(out, outputs, sizeof outputs);
    return 0;
}

int legs_check_state(const LegState *s, char *msg, size_t size)
{
    double phi[4][4], gamma[4][3];
    int leg, i;
    if (legs_check_params(&s->params, msg, size))
        return -1;
    if (!isfinite(s->start_time) || !(s->steps >= 0 && s->steps <= 9007199254740992LL))
        return fail(msg, size, "start time %g s, %lld internal steps", s->start_time, s->steps);
    legs_discretise(&s->params, phi, gamma);
    if (memcmp(phi, s->phi, sizeof phi) || memcmp(gamma, s->gamma, sizeof gamma))
        return fail(msg, size, "the discretised model is not that of the parameters");
    for (leg = 0; leg < LEGS_N; leg++) {
        if (s->stance[leg] > 1 || s->command_on[0][leg] > 1 || s->command_on[1][leg] > 1)
            return fail(msg, size, "phase or command flags of %s are not 0 or 1", LEGS_NAMES[leg]);
        if (!(s->x[2][leg] >= s->params.angle_min && s->x[2][leg] <= s->params.angle_max))
            return fail(msg, size, "angle of %s outside angle_min..angle_max", LEGS_NAMES[leg]);
    }
    for (i = 0; i < 4; i++)
        if (!all_finite(s->x[i], LEGS_N))
            return fail(msg, size, "a %s is not finite", LEGS_STATE_NAMES[i]);
    if (!isfinite(s->body_position))
        return fail(msg, size, "body_position is not finite");
    double out[LEGS_N_OUTPUTS];
    return check_finite(s, "in the state", 0.0, out, msg, size);
}
