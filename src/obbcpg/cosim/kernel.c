/* The master's stepping loop in C, for native FMUs (see kernel.py).
 *
 * One call runs the communication steps n0 .. n1-1 of a plan the Python master made: a
 * list of operations per step (batched sets, doSteps, batched gets, in the order of the
 * coupling semantics) on the master's own buffers, and the recorded values picked from its
 * value stores into the result's rows after each step that ends on a recorded point. Every FMI function
 * is the binary's own, called through its address; the arithmetic (t = start + n h, the
 * int-to-double copy of a record) is the Python loop's, so the traces are the same bits.
 * Needs only the C standard library and POSIX's clock_gettime (no FMI header: the FMI types are
 * spelled out).
 */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdbool.h>
#include <stddef.h>
#include <string.h>
#include <time.h>

enum { OP_SET = 0, OP_STEP = 1, OP_GET = 2 };
/* Value kinds: double, int (FMI 2 Integer and Boolean, FMI 3 Int32), FMI 3 Boolean held as int. */
enum { KIND_REAL = 0, KIND_INT = 1, KIND_BOOL = 2 };
enum { MAX_BOOLS = 256 };

typedef int (*step2_fn)(void *, double, double, int);
typedef int (*step3_fn)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*values2_fn)(void *, const unsigned int *, size_t, void *);
typedef int (*values3_fn)(void *, const unsigned int *, size_t, void *, size_t);

typedef struct {
    int op, fmi3, kind, has_last;  /* has_last: `last` holds the values last set */
    void *fn, *instance;
    const unsigned int *vr;
    size_t n;
    void *buffer;                  /* set: the values to set; get: where the values go */
    const ptrdiff_t *gather;       /* set: store slots to gather into `buffer` first, or NULL */
    const void *store;             /* the store `gather` indexes */
    void *last;                    /* set: the values last set (n values) */
} obb_op;

typedef struct {
    const void *store;             /* a value store of doubles or ints */
    int kind;
    size_t n;                      /* recorded values of this store */
    const ptrdiff_t *slots;        /* their slots in the store */
    const ptrdiff_t *columns;      /* their columns in the result's rows */
    double *rows;                  /* the result's rows, `width` doubles each */
    size_t width;
} obb_record;

typedef struct {
    obb_op *ops;
    int n_ops;
    const obb_record *records;
    int n_records;
    double start, h;
    long long every;               /* record after each step that ends on a multiple of this */
    /* per call */
    long long n0, n1;
    int skip_sets;                 /* the first step without an initial exchange: no sets */
    /* results */
    long long rows;                /* rows recorded so far (updated at each record) */
    long long at;                  /* the step of a refused call */
    int failed;                    /* the operation refused, or -1 */
    double max_seconds;            /* > 0: return after the step that ends past this much wall time */
    long long reached;             /* the step the call stopped before (n1, or earlier past max_seconds) */
} obb_plan;

static size_t size_of(int kind) { return kind == KIND_REAL ? sizeof(double) : sizeof(int); }

static int call_values(obb_op *op, int set) {
    if (!op->fmi3)
        return ((values2_fn)op->fn)(op->instance, op->vr, op->n, op->buffer);
    if (op->kind != KIND_BOOL)
        return ((values3_fn)op->fn)(op->instance, op->vr, op->n, op->buffer, op->n);
    bool bools[MAX_BOOLS];
    int *ints = (int *)op->buffer;
    if (set) {
        for (size_t j = 0; j < op->n; j++) bools[j] = ints[j] != 0;
        return ((values3_fn)op->fn)(op->instance, op->vr, op->n, bools, op->n);
    }
    int status = ((values3_fn)op->fn)(op->instance, op->vr, op->n, bools, op->n);
    for (size_t j = 0; j < op->n; j++) ints[j] = bools[j];
    return status;
}

static int set_values(obb_op *op) {
    size_t size = size_of(op->kind), bytes = op->n * size;
    if (op->gather) {
        if (op->kind == KIND_REAL)
            for (size_t j = 0; j < op->n; j++) ((double *)op->buffer)[j] = ((const double *)op->store)[op->gather[j]];
        else
            for (size_t j = 0; j < op->n; j++) ((int *)op->buffer)[j] = ((const int *)op->store)[op->gather[j]];
    }
    if (op->has_last && memcmp(op->buffer, op->last, bytes) == 0)
        return 0;  /* an input keeps its value until set: set only a change */
    int status = call_values(op, 1);
    if (status == 0 || status == 1) {
        memcpy(op->last, op->buffer, bytes);
        op->has_last = 1;
    }
    return status;
}

static void record(obb_plan *plan, long long row) {
    for (int r = 0; r < plan->n_records; r++) {
        const obb_record *rec = &plan->records[r];
        double *out = rec->rows + (size_t)row * rec->width;
        if (rec->kind == KIND_REAL)
            for (size_t j = 0; j < rec->n; j++) out[rec->columns[j]] = ((const double *)rec->store)[rec->slots[j]];
        else
            for (size_t j = 0; j < rec->n; j++) out[rec->columns[j]] = (double)((const int *)rec->store)[rec->slots[j]];
    }
    plan->rows = row + 1;
}

/* Monotonic wall time (s): a vDSO read, cheap enough for every step (CPU time, clock(), is a
 * system call, which cost a native step about a microsecond). */
static double seconds_now(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

/* Steps plan->n0 .. n1-1. Returns 0, or the status of the refused call (plan->failed, plan->at): any but
 * OK (0) and Warning (1), also one outside the standard's set (a negative one among them). */
int obb_steps(obb_plan *plan) {
    bool event, terminate, early;
    double last_time;
    const double began = seconds_now();
    plan->failed = -1;
    for (long long n = plan->n0; n < plan->n1; n++) {
        double t = plan->start + (double)n * plan->h;
        for (int i = 0; i < plan->n_ops; i++) {
            obb_op *op = &plan->ops[i];
            int status;
            if (op->op == OP_SET) {
                if (plan->skip_sets)
                    continue;
                status = set_values(op);
            } else if (op->op == OP_STEP) {
                status = op->fmi3 ? ((step3_fn)op->fn)(op->instance, t, plan->h, true, &event, &terminate, &early,
                                                       &last_time)
                                  : ((step2_fn)op->fn)(op->instance, t, plan->h, 1);
            } else {
                status = call_values(op, 0);
            }
            if (status != 0 && status != 1) { /* discard, error, fatal, or no FMI status at all */
                plan->failed = i;
                plan->at = n;
                return status;
            }
        }
        if ((n + 1) % plan->every == 0)
            record(plan, (n + 1) / plan->every);
        if (plan->max_seconds > 0 && n + 1 < plan->n1 &&
            seconds_now() - began > plan->max_seconds) {
            plan->reached = n + 1; /* a Ctrl-C noted meanwhile is seen before the next call */
            return 0;
        }
    }
    plan->reached = plan->n1;
    return 0;
}
