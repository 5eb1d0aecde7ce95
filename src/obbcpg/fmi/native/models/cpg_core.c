/* The OBB network of cpg_core.h; every formula names the Python it ports. */
#include "cpg_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fail.h"
#include "numfmt.h"

/* no fused multiply-add: each operation rounds once, as numpy's do (gcc: -ffp-contract=off) */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

int cpg_check_reversibility(const char *name, long long value, char *msg, size_t size)
{
    if (value < 1)
        return fail(msg, size, "%s = %lld: a reversibility must be >= 1", name, value);
    if (value > CPG_MAX_REVERSIBILITY)
        return fail(msg, size, "%s = %lld: a reversibility must be <= %lld in the native FMUs", name, value,
                    CPG_MAX_REVERSIBILITY);
    return 0;
}

int cpg_check_reversibilities(const CpgTopology *t, const long long *r, char *msg, size_t size)
{
    char name[128];
    int n;
    for (n = 0; n < t->n_neurons; n++) {
        if (r[n] >= 1 && r[n] <= CPG_MAX_REVERSIBILITY)
            continue; /* the usual case: no name to write */
        snprintf(name, sizeof name, "r_%s", t->neurons[n]);
        return cpg_check_reversibility(name, r[n], msg, size);
    }
    return 0;
}

int cpg_check_update_period(const char *name, double period, char *msg, size_t size)
{
    char text[NUMFMT_SIZE];
    if (!name)
        name = "update_period";
    if (!isfinite(period) || period <= 0)
        return fail(msg, size, "%s = %s: must be a finite number of seconds > 0", name, numfmt_repr(text, period));
    return 0;
}

static long long gcd(long long a, long long b)
{
    while (b) {
        long long c = a % b;
        a = b;
        b = c;
    }
    return a;
}

/* params.r_prime: 10 ** len(str(max(r_a, r_b))) */
static long long r_prime(long long r_a, long long r_b)
{
    long long m = r_a > r_b ? r_a : r_b, scale = 1;
    do {
        scale *= 10;
        m /= 10;
    } while (m);
    return scale;
}

int cpg_edge_params(long long r_a, long long r_b, CpgEdgeParams *p, char *msg, size_t size)
{
    if (cpg_check_reversibility("r_i", r_a, msg, size) || cpg_check_reversibility("r_j", r_b, msg, size))
        return -1;
    p->r_a = r_a;
    p->r_b = r_b;
    p->r_prime = r_prime(r_a, r_b);
    p->f = r_a + r_b - gcd(r_a, r_b);
    /* float(Fraction(n, d)) is n / d correctly rounded: one IEEE division of exact doubles */
    p->theta_a = (double)r_a / (double)p->f;
    p->theta_b = (double)(p->f - r_a) / (double)p->f; /* 1 - theta_a, exactly, then rounded */
    p->w_ab = (double)r_a / (double)p->r_prime;
    p->w_ba = (double)r_b / (double)p->r_prime;
    return 0;
}

/* FastCpg._set_r, on reversibilities already checked */
static void set_r(CpgState *s, const CpgTopology *t, const long long *r)
{
    int e, n;
    CpgEdgeParams p;
    for (n = 0; n < t->n_neurons; n++)
        s->r[n] = r[n];
    for (e = 0; e < t->n_edges; e++) {
        cpg_edge_params(r[t->edges[e][0]], r[t->edges[e][1]], &p, NULL, 0);
        s->theta[e][0] = p.theta_a + CPG_TIE;
        s->theta[e][1] = p.theta_b + CPG_TIE;
        s->minus_w_ab[e] = -p.w_ab;
        s->w_ba[e] = p.w_ba;
    }
}

/* FastCpg._fire: a neuron fires iff every one of its edge sides is above its threshold */
static void fire(CpgState *s, const CpgTopology *t)
{
    int e, n;
    for (n = 0; n < t->n_neurons; n++)
        s->v[n] = 1;
    for (e = 0; e < t->n_edges; e++) {
        if (!(s->M[e][0] > s->theta[e][0]))
            s->v[t->edges[e][0]] = 0;
        if (!(s->M[e][1] > s->theta[e][1]))
            s->v[t->edges[e][1]] = 0;
    }
}

static int same_r(const CpgState *s, const CpgTopology *t, const long long *r)
{
    int n;
    for (n = 0; n < t->n_neurons; n++)
        if (s->r[n] != r[n])
            return 0;
    return 1;
}

int cpg_init(CpgState *s, const CpgTopology *t, const long long *r, const double (*M)[2], char *msg, size_t size)
{
    char text[NUMFMT_SIZE];
    int e, side;
    if (t->n_neurons < 1 || t->n_neurons > CPG_MAX_NEURONS || t->n_edges < 1 || t->n_edges > CPG_MAX_EDGES)
        return fail(msg, size, "network of %d neurons and %d edges: the native build holds 1..%d neurons, 1..%d edges",
                    t->n_neurons, t->n_edges, CPG_MAX_NEURONS, CPG_MAX_EDGES);
    for (e = 0; e < t->n_edges; e++)
        for (side = 0; side < 2; side++)
            if (!isfinite(M[e][side]))
                return fail(msg, size, "M_%s_start = %s: must be a finite number", t->neurons[t->edges[e][side]],
                            numfmt_repr(text, M[e][side]));
    if (cpg_check_reversibilities(t, r, msg, size))
        return -1;
    memset(s, 0, sizeof *s);
    for (e = 0; e < t->n_edges; e++) {
        s->M[e][0] = M[e][0];
        s->M[e][1] = M[e][1];
    }
    s->k = 0;
    set_r(s, t, r);
    fire(s, t);
    return 0;
}

int cpg_step(CpgState *s, const CpgTopology *t, const long long *r, char *msg, size_t size)
{
    int e;
    if (r && cpg_check_reversibilities(t, r, msg, size))
        return -1;
    for (e = 0; e < t->n_edges; e++) {
        /* delta = -w_ab * v[a]; delta += w_ba * v[b]: numpy's two roundings, in this order */
        double delta = s->minus_w_ab[e] * (double)s->v[t->edges[e][0]];
        delta += s->w_ba[e] * (double)s->v[t->edges[e][1]];
        s->M[e][0] += delta;
        s->M[e][1] -= delta;
    }
    if (r && !same_r(s, t, r))
        set_r(s, t, r);
    s->k += 1;
    fire(s, t);
    return 0;
}

long long cpg_last_update_within(double elapsed, double period)
{
    double last = floor(elapsed / period + CPG_TIME_TOLERANCE);
    if (!(last > -CPG_MAX_UPDATE_INDEX)) /* NaN too: a count no step reaches */
        return -CPG_MAX_UPDATE_INDEX;
    return last < CPG_MAX_UPDATE_INDEX ? (long long)last : CPG_MAX_UPDATE_INDEX;
}

long long cpg_updates_due(const CpgState *s, double start_time, double period, double t, double h, char *msg,
                          size_t size)
{
    char text[NUMFMT_SIZE];
    long long last;
    if (!(isfinite(h) && h >= 0))
        return fail(msg, size, "step size h = %s: must be finite and >= 0", numfmt_repr(text, h));
    last = cpg_last_update_within(t + h - start_time, period);
    return last <= s->k ? 0 : last - s->k; /* 0 <= k, last <= CPG_MAX_UPDATE_INDEX: no overflow */
}

double cpg_next_update_time(const CpgState *s, double start_time, double period)
{
    return start_time + (double)(s->k + 1) * period;
}

long long cpg_do_step(CpgState *s, const CpgTopology *t, double start_time, double period, double time, double h,
                      const long long *r, char *msg, size_t size)
{
    long long due = cpg_updates_due(s, start_time, period, time, h, msg, size), i;
    if (due <= 0)
        return due;
    if (r && cpg_check_reversibilities(t, r, msg, size))
        return -1;
    for (i = 0; i < due; i++)
        cpg_step(s, t, r, NULL, 0);
    return due;
}

int cpg_check_state(const CpgState *s, const CpgTopology *t, long long max_r, char *msg, size_t size)
{
    CpgState derived;
    int e, n;
    if (!(s->k >= 0 && s->k < CPG_MAX_UPDATE_INDEX))
        return fail(msg, size, "update counter k = %lld: must lie in 0..%lld", s->k, CPG_MAX_UPDATE_INDEX - 1);
    for (n = 0; n < t->n_neurons; n++) {
        if (!(s->r[n] >= 1 && s->r[n] <= max_r))
            return fail(msg, size, "r_%s = %lld in force: must lie in 1..%lld", t->neurons[n], s->r[n], max_r);
        if (s->v[n] > 1)
            return fail(msg, size, "output of %s = %u: must be 0 or 1", t->neurons[n], (unsigned)s->v[n]);
    }
    for (e = 0; e < t->n_edges; e++)
        if (!isfinite(s->M[e][0]) || !isfinite(s->M[e][1]))
            return fail(msg, size, "a potential of edge %s-%s is not finite", t->neurons[t->edges[e][0]],
                        t->neurons[t->edges[e][1]]);
    memcpy(&derived, s, sizeof derived);
    set_r(&derived, t, s->r);
    fire(&derived, t);
    if (memcmp(derived.theta, s->theta, sizeof s->theta) || memcmp(derived.minus_w_ab, s->minus_w_ab,
                                                                   sizeof s->minus_w_ab) ||
        memcmp(derived.w_ba, s->w_ba, sizeof s->w_ba) || memcmp(derived.v, s->v, sizeof s->v))
        return fail(msg, size, "thresholds, weights or outputs are not those of the potentials and reversibilities");
    return 0;
}

/* ---- exact start-up orbit check ---------------------------------------------------------
 * With r fixed, potentials move by whole multiples of 1/r' per edge: M_a = M_a0 + n / r',
 * M_b = M_b0 - n / r' with one integer n per edge, the whole exact state. Side a is above
 * theta_a = r_a / f iff n > lo, side b above theta_b = (f - r_a) / f iff n < hi, with the
 * integer bounds lo, hi computed once in 128-bit arithmetic. */

typedef __int128 wide;

#define EXACT_CLAMP ((wide)1 << 62)

static int mul(wide a, wide b, wide *out) { return __builtin_mul_overflow(a, b, out); }
static int sub(wide a, wide b, wide *out) { return __builtin_sub_overflow(a, b, out); }

static wide floor_div(wide a, wide b) /* b > 0 */
{
    wide q = a / b;
    if (a % b != 0 && a < 0)
        q -= 1;
    return q;
}

static long long clamp(wide x)
{
    if (x > EXACT_CLAMP)
        return (long long)EXACT_CLAMP;
    if (x < -EXACT_CLAMP)
        return -(long long)EXACT_CLAMP;
    return (long long)x;
}

typedef struct {
    int n_edges, n_neurons;
    int a[CPG_MAX_EDGES], b[CPG_MAX_EDGES];
    long long r_a[CPG_MAX_EDGES], r_b[CPG_MAX_EDGES];
    long long lo[CPG_MAX_EDGES], hi[CPG_MAX_EDGES];
} Exact;

static void exact_fire(const Exact *x, const long long *n, unsigned char *v)
{
    int e;
    memset(v, 1, (size_t)x->n_neurons);
    for (e = 0; e < x->n_edges; e++) {
        if (!(n[e] > x->lo[e]))
            v[x->a[e]] = 0;
        if (!(n[e] < x->hi[e]))
            v[x->b[e]] = 0;
    }
}

/* ExactCpg.step without transitions, on the integer state n */
static void exact_step(const Exact *x, long long *n)
{
    unsigned char v[CPG_MAX_NEURONS];
    int e;
    exact_fire(x, n, v);
    for (e = 0; e < x->n_edges; e++)
        n[e] += -x->r_a[e] * v[x->a[e]] + x->r_b[e] * v[x->b[e]];
}

static int same_state(const long long *p, const long long *q, int edges)
{
    return memcmp(p, q, sizeof *p * (size_t)edges) == 0;
}

int cpg_check_start(const CpgTopology *t, const long long *r, const CpgFraction (*M0)[2], const char *what,
                    CpgOrbit *orbit, char *msg, size_t size)
{
    Exact x;
    CpgEdgeParams p;
    long long tortoise[CPG_MAX_EDGES], hare[CPG_MAX_EDGES], steps = 0, power = 1, lam = 1, mu = 0, i;
    const long long cap = 4 * ((long long)CPG_ORBIT_MAX_UPDATES + 2);
    CpgOrbit found;
    unsigned char v[CPG_MAX_NEURONS];
    int e, n;

    if (t->n_neurons < 1 || t->n_neurons > CPG_MAX_NEURONS || t->n_edges < 1 || t->n_edges > CPG_MAX_EDGES)
        return fail(msg, size, "network of %d neurons and %d edges: the native build holds 1..%d neurons, 1..%d edges",
                    t->n_neurons, t->n_edges, CPG_MAX_NEURONS, CPG_MAX_EDGES);
    if (cpg_check_reversibilities(t, r, msg, size))
        return -1;
    x.n_edges = t->n_edges;
    x.n_neurons = t->n_neurons;
    for (e = 0; e < t->n_edges; e++) {
        wide pa = M0[e][0].num, qa = M0[e][0].den, pb = M0[e][1].num, qb = M0[e][1].den, rp, f, ra, c1, c2, c, d;
        int overflow = 0;
        if (qa == 0 || qb == 0)
            return fail(msg, size, "edge %s-%s: a start potential has denominator 0", t->neurons[t->edges[e][0]],
                        t->neurons[t->edges[e][1]]);
        if (qa < 0) {
            pa = -pa;
            qa = -qa;
        }
        if (qb < 0) {
            pb = -pb;
            qb = -qb;
        }
        x.a[e] = t->edges[e][0];
        x.b[e] = t->edges[e][1];
        cpg_edge_params(r[x.a[e]], r[x.b[e]], &p, NULL, 0);
        x.r_a[e] = p.r_a;
        x.r_b[e] = p.r_b;
        rp = p.r_prime;
        f = p.f;
        ra = p.r_a;
        /* a: pa/qa + n/r' > ra/f  <=>  n qa f > ra qa r' - pa r' f  <=>  n > floor(that / (qa f)) */
        overflow |= mul(ra, qa, &c1) || mul(c1, rp, &c1) || mul(pa, rp, &c2) || mul(c2, f, &c2) || sub(c1, c2, &c)
                    || mul(qa, f, &d);
        if (!overflow)
            x.lo[e] = clamp(floor_div(c, d));
        /* b: pb/qb - n/r' > (f - ra)/f  <=>  n qb f < pb r' f - (f - ra) qb r'  <=>  n < ceil(that / (qb f)) */
        overflow |= mul(pb, rp, &c1) || mul(c1, f, &c1) || mul(f - ra, qb, &c2) || mul(c2, rp, &c2) || sub(c1, c2, &c)
                    || mul(qb, f, &d);
        if (!overflow)
            x.hi[e] = clamp(-floor_div(-c, d));
        if (overflow)
            return fail(msg, size, "%s: edge %s-%s: start potentials and reversibilities too large for the exact check",
                        what, t->neurons[x.a[e]], t->neurons[x.b[e]]);
    }
    /* Brent's cycle detection on the exact state: transient mu and period lam exactly as
     * periodic_orbit's table of seen states gives them, in O(edges) memory. */
    memset(tortoise, 0, sizeof tortoise);
    memcpy(hare, tortoise, sizeof hare);
    exact_step(&x, hare);
    steps = 1;
    while (!same_state(tortoise, hare, x.n_edges)) {
        if (steps > cap)
            return fail(msg, size, "no periodic orbit within %d updates", CPG_ORBIT_MAX_UPDATES);
        if (power == lam) {
            memcpy(tortoise, hare, sizeof hare);
            power *= 2;
            lam = 0;
        }
        exact_step(&x, hare);
        steps++;
        lam++;
    }
    memset(tortoise, 0, sizeof tortoise);
    memset(hare, 0, sizeof hare);
    for (i = 0; i < lam; i++)
        exact_step(&x, hare);
    while (!same_state(tortoise, hare, x.n_edges)) {
        exact_step(&x, tortoise);
        exact_step(&x, hare);
        mu++;
    }
    if (mu + lam > CPG_ORBIT_MAX_UPDATES)
        return fail(msg, size, "no periodic orbit within %d updates", CPG_ORBIT_MAX_UPDATES);
    found.transient = mu;
    found.period = lam;
    memset(found.fired, 0, sizeof found.fired);
    found.never_fires = -1;
    for (i = 0; i < lam; i++) { /* tortoise is the first state of the cycle */
        exact_fire(&x, tortoise, v);
        for (n = 0; n < t->n_neurons; n++)
            found.fired[n] += v[n];
        exact_step(&x, tortoise);
    }
    for (n = t->n_neurons - 1; n >= 0; n--)
        if (found.fired[n] == 0)
            found.never_fires = n;
    if (orbit)
        *orbit = found;
    n = found.never_fires;
    if (n >= 0)
        return fail(msg, size,
                        "%s: neuron %s never fires: after %lld updates the network repeats a cycle of %lld without it "
                        "(deadlock or starvation)",
                        what, t->neurons[n], found.transient, found.period);
    return 0;
}
