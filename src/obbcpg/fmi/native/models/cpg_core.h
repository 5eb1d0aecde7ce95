/* An OBB network in C: exactly the arithmetic of obbcpg's FastCpg (float64, TIE = 1e-9), the
 * parameter derivation of EdgeParams.derive, the update-time rule of the CPG FMUs, and the
 * start-up orbit check of NetworkModel.check_start in exact integer arithmetic.
 *
 * Knows nothing of FMI. A network is a CpgTopology (neurons, edges (a, b) as index pairs);
 * its state is a CpgState, plain data without pointers: copying the struct (memcpy) saves
 * and restores everything that determines the future, also across processes.
 *
 * Sizes are fixed at compile time: define CPG_MAX_NEURONS and CPG_MAX_EDGES before including
 * this header (the generated header of each FMU does), else the defaults below apply.
 *
 * Functions that can refuse return 0 on success and -1 on error, writing a one-line message
 * (no trailing newline) into msg (size bytes, may be NULL); a refused call changes nothing.
 *
 * Build with -ffp-contract=off (and no -ffast-math): the results must be the IEEE operations
 * of numpy, one rounding each, for the firing sequences to equal the Python flavour's.
 */
#ifndef OBBCPG_CPG_CORE_H
#define OBBCPG_CPG_CORE_H

#include <stddef.h>

#ifndef CPG_MAX_NEURONS
#define CPG_MAX_NEURONS 16
#endif
#ifndef CPG_MAX_EDGES
#define CPG_MAX_EDGES 32
#endif

/* Distance from a threshold (potential units) below which a potential counts as on it. */
#define CPG_TIE 1e-9
/* Relative tolerance on update instants (fmislave.TIME_TOLERANCE). */
#define CPG_TIME_TOLERANCE 1e-9
/* check_start gives up when no exact state repeats within this many updates (periodic_orbit). */
#define CPG_ORBIT_MAX_UPDATES 100000
/* Largest reversibility the native arithmetic accepts (r' = 10^digits must stay exact). */
#define CPG_MAX_REVERSIBILITY 999999999999999LL
/* Update indices are kept within +-2^62 (cpg_last_update_within): counts never overflow. */
#define CPG_MAX_UPDATE_INDEX 4611686018427387904LL
/* A message buffer that holds every message of this module. */
#define CPG_MESSAGE_SIZE 512

typedef struct {
    int n_neurons;
    int n_edges;
    const char *neurons[CPG_MAX_NEURONS]; /* names, as in the network file */
    int edges[CPG_MAX_EDGES][2];          /* (a, b) neuron indices; a is the edge's i side */
} CpgTopology;

/* The parameters of one edge a-b (params.EdgeParams), the exact integers and the doubles
 * float(Fraction) gives (each correctly rounded). */
typedef struct {
    long long r_a, r_b, r_prime, f;
    double theta_a, theta_b; /* r_a / f and (f - r_a) / f */
    double w_ab, w_ba;       /* r_a / r' and r_b / r' */
} CpgEdgeParams;

typedef struct {
    long long k;                          /* updates done */
    long long r[CPG_MAX_NEURONS];         /* reversibilities in force */
    unsigned char v[CPG_MAX_NEURONS];     /* outputs: 1 firing, 0 silent */
    double M[CPG_MAX_EDGES][2];           /* potential of a's side, of b's side, per edge */
    /* derived from r (FastCpg._set_r): */
    double theta[CPG_MAX_EDGES][2];       /* threshold + CPG_TIE */
    double minus_w_ab[CPG_MAX_EDGES];
    double w_ba[CPG_MAX_EDGES];
} CpgState;

/* An exact rational start potential num / den (den != 0), as the network file gives it. */
typedef struct {
    long long num, den;
} CpgFraction;

/* Where the exact network goes without transitions (simulate.Orbit). */
typedef struct {
    long long transient;                 /* updates before the state first repeats */
    long long period;                    /* updates in one cycle */
    long long fired[CPG_MAX_NEURONS];    /* firings per neuron in one cycle */
    int never_fires;                     /* first neuron with fired 0, -1 if none */
} CpgOrbit;

/* params.check_reversibility: "<name> = <value>: a reversibility must be >= 1". */
int cpg_check_reversibility(const char *name, long long value, char *msg, size_t size);

/* One reversibility per neuron, each checked under the name r_<neuron>. */
int cpg_check_reversibilities(const CpgTopology *t, const long long *r, char *msg, size_t size);

/* params.check_update_period under the given name (NULL: "update_period"). */
int cpg_check_update_period(const char *name, double period, char *msg, size_t size);

/* EdgeParams.derive(r_a, r_b); the reversibilities are checked as r_i and r_j. */
int cpg_edge_params(long long r_a, long long r_b, CpgEdgeParams *p, char *msg, size_t size);

/* FastCpg(topology, r, M): M[e][0], M[e][1] start potentials of a's and b's side of edge e
 * (the doubles float(Fraction) gives; finite, else refused naming M_<neuron>_start). */
int cpg_init(CpgState *s, const CpgTopology *t, const long long *r, const double (*M)[2],
             char *msg, size_t size);

/* FastCpg.step(r): one update; r (one per neuron, NULL = unchanged) sets the thresholds of
 * this update and the weights of the next. A bad r refuses the update, state kept. */
int cpg_step(CpgState *s, const CpgTopology *t, const long long *r, char *msg, size_t size);

/* fmislave.last_update_within: floor(elapsed / period + 1e-9), within +-CPG_MAX_UPDATE_INDEX
 * (NaN gives -CPG_MAX_UPDATE_INDEX): every float-to-integer conversion is in range. */
long long cpg_last_update_within(double elapsed, double period);

/* The number of updates a step (t, t + h] performs (update k at start_time + k * period),
 * 0 if none; -1 with a message if h is not finite and >= 0. */
long long cpg_updates_due(const CpgState *s, double start_time, double period, double t, double h,
                          char *msg, size_t size);

/* The time of the next update, start_time + (k + 1) * period (where inputs are checked). */
double cpg_next_update_time(const CpgState *s, double start_time, double period);

/* CpgSlave.advance: every update inside (t, t + h] with the reversibilities r (NULL =
 * unchanged), checked once before the first update. Returns the number of updates done
 * (0: nothing changed) or -1 with a message and the state kept. */
long long cpg_do_step(CpgState *s, const CpgTopology *t, double start_time, double period,
                      double time, double h, const long long *r, char *msg, size_t size);

/* Is s a state of network t? 0 <= k < CPG_MAX_UPDATE_INDEX, every r in force in 1..max_r,
 * outputs 0 or 1, finite potentials, and thresholds, weights and outputs exactly those
 * cpg_init / cpg_step derive from r and M. -1 with a message naming the first that is not. */
int cpg_check_state(const CpgState *s, const CpgTopology *t, long long max_r, char *msg, size_t size);

/* NetworkModel.check_start: run the exact network (rational start potentials M0, fixed r)
 * to its periodic orbit; refuse naming the first neuron that never fires in it:
 * "<what>: neuron <n> never fires: after T updates the network repeats a cycle of P without
 * it (deadlock or starvation)", or "no periodic orbit within 100000 updates". orbit (may be
 * NULL) receives the orbit when one was found, also when a neuron never fires in it. Integer arithmetic throughout (128-bit where products need it, overflow refused). */
int cpg_check_start(const CpgTopology *t, const long long *r, const CpgFraction (*M0)[2], const char *what,
                    CpgOrbit *orbit, char *msg, size_t size);

#endif
