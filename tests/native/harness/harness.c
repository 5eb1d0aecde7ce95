/* harness.c -- a hostile FMI importer for one native FMU, compiled with its sources (FMI 2 and
 * FMI 3 wrappers, model.c, cores) under the sanitizers by tests/native/test_hostile_native.py.
 *
 *   harness [calls|arguments|values|fuzz ...]     (default: all four suites, FMI 2 then FMI 3)
 *
 * Suites (every case a fresh instance, freed at its end):
 *   calls      every function of the FMI version's API, benign and hostile arguments, in every
 *              state: Instantiated, Initialization Mode, Step Mode, Terminated, Error after a
 *              refused initialisation (a NaN Real parameter, or a NaN start time), Instantiated after a reset from Step Mode; then a probe
 *              (every output, a doStep, a state saved, serialised, read back and restored);
 *   arguments  doStep with every pair of hostile currentCommunicationPoint and step size;
 *   values     every parameter and input set to each hostile value of its type (also with every
 *              Boolean input true), initialised, five steps;
 *   fuzz       the serialised state of Step Mode (after steps with every Boolean input true):
 *              every byte mutated once (xor with a nonzero mask), then FUZZ_RANDOM seeded
 *              mutations of aligned 8-byte fields with special values; each read back, and
 *              if accepted, restored and stepped.
 * The oracle, after every call that returns OK: every Real output finite, the 0/1 outputs
 * (flexor_*, extensor_*, contact_*, v_*) 0.0 or 1.0, every r_*_eff output >= 1 in Step Mode;
 * a doStep accepted only for a finite currentCommunicationPoint at the instance's time and a
 * finite step > 0, the time then t + h; a doStep refused with Discard leaves the serialised
 * state as it was. A violation counts as a wrong value with OK.
 *
 * Each suite runs in a child process; a child that dies (a sanitizer report: built with
 * -fno-sanitize-recover, any report ends it) or hangs (SIGALRM after HANG_SECONDS on one
 * case) is counted against the case it was in, and a new child goes on with the next case.
 * Prints one line per FMI version and suite: cases, sanitizer reports, hangs, wrong values
 * with OK (and the first few violations); exits 1 if any count is not 0. */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "harness.h"
#include "model.h"

#define HANG_SECONDS 10
#define FUZZ_RANDOM 2000
#define H 0.01

typedef struct {
    long next;       /* the case a child is in */
    long wrong;      /* wrong values with OK */
    long mutations;  /* fuzz mutations tried */
    long accepted;   /* of them, restored (the state was read back and set) */
    size_t reference_size;              /* the fuzz suite's state, made by a child */
    unsigned char reference[1 << 16];
} Shared;

static Shared *shared;
static const Api *api;

static void wrong(long index, const char *what) {
    if (shared->wrong++ < 5) fprintf(stderr, "  fmi%d case %ld: wrong value with OK: %s\n", api->version, index, what);
}

static int starts(const char *name, const char *prefix) { return strncmp(name, prefix, strlen(prefix)) == 0; }

/* The oracle on every output; `stepping`: the instance is in Step Mode. */
static void check_outputs(void *c, long index, int stepping) {
    char what[256];
    for (uint32_t vr = 0; vr < N_VARIABLES; vr++) {
        const ModelVariable *v = &MODEL_VARIABLES[vr];
        if (v->causality != MODEL_OUTPUT) continue;
        if (v->type == MODEL_REAL) {
            double x = 0;
            if (api->get_real(c, &vr, 1, &x)) { snprintf(what, sizeof what, "get %s refused", v->name); wrong(index, what); continue; }
            int binary = starts(v->name, "flexor_") || starts(v->name, "extensor_") || starts(v->name, "contact_") ||
                         starts(v->name, "v_");
            if (!isfinite(x) || (binary && x != 0.0 && x != 1.0)) {
                snprintf(what, sizeof what, "%s = %g", v->name, x);
                wrong(index, what);
            }
        } else if (v->type == MODEL_INTEGER) {
            int32_t x = 0;
            if (api->get_integer(c, &vr, 1, &x)) { snprintf(what, sizeof what, "get %s refused", v->name); wrong(index, what); continue; }
            if (stepping && starts(v->name, "r_") && x < 1) {
                snprintf(what, sizeof what, "%s = %d in Step Mode", v->name, (int)x);
                wrong(index, what);
            }
        } else if (v->type == MODEL_BOOLEAN) {
            int x = 0;
            if (api->get_boolean(c, &vr, 1, &x) == 0 && x != 0 && x != 1) wrong(index, "a Boolean output not 0 or 1");
        }
    }
}

/* The serialised state of c into a malloc'd buffer (*size bytes); NULL if refused. */
static unsigned char *snapshot(void *c, size_t *size) {
    void *state = NULL;
    unsigned char *bytes = NULL;
    if (api->get_state(c, &state) == 0 && api->state_size(c, state, size) == 0) {
        bytes = malloc(*size);
        if (bytes && api->serialize(c, state, bytes, *size)) { free(bytes); bytes = NULL; }
    }
    if (state) api->free_state(c, &state);
    return bytes;
}

/* doStep(t, h) with the oracle: accepted only when legal, state kept when discarded. */
static int step(void *c, long index, double t, double h) {
    double now = 0, after = 0;
    size_t before_size = 0, after_size = 0;
    int mode_ok = api->time(c, &now) == 0;
    unsigned char *before = snapshot(c, &before_size);
    int status = api->do_step(c, t, h);
    char what[256];
    if (status == 0) {
        int legal = mode_ok && isfinite(t) && isfinite(h) && h > 0 && fabs(t - now) <= 1e-9 * fmax(fabs(now), h);
        if (!legal) {
            snprintf(what, sizeof what, "doStep(%g, %g) accepted at t = %g", t, h, now);
            wrong(index, what);
        }
        if (api->time(c, &after) == 0 && after != t + h) {
            snprintf(what, sizeof what, "time %g after doStep(%g, %g)", after, t, h);
            wrong(index, what);
        }
        check_outputs(c, index, 1);
    } else if (status == 2 && before) {
        unsigned char *kept = snapshot(c, &after_size);
        if (!kept || after_size != before_size || memcmp(kept, before, before_size) != 0)
            wrong(index, "a discarded doStep changed the state");
        free(kept);
    }
    free(before);
    return status;
}

static void *fresh(void) {
    void *c = api->instantiate("hostile", INSTANTIATION_TOKEN);
    if (!c) { fprintf(stderr, "instantiate refused\n"); exit(2); }
    return c;
}

static int first_real_parameter(void) {
    for (int vr = 0; vr < N_VARIABLES; vr++)
        if (MODEL_VARIABLES[vr].causality == MODEL_PARAMETER && MODEL_VARIABLES[vr].type == MODEL_REAL) return vr;
    return -1;
}

/* Every Boolean input true (transitions in force for the CPGs). */
static void booleans_on(void *c) {
    for (uint32_t vr = 0; vr < N_VARIABLES; vr++)
        if (MODEL_VARIABLES[vr].causality == MODEL_INPUT && MODEL_VARIABLES[vr].type == MODEL_BOOLEAN) {
            int on = 1;
            api->set_boolean(c, &vr, 1, &on);
        }
}

static void steps(void *c, long index, int n) {
    for (int i = 0; i < n; i++) {
        double t = 0;
        if (api->time(c, &t) || step(c, index, t, H)) return;
    }
}

/* A fresh instance in state `s` (see the calls suite). */
static void *in_state(int s, long index) {
    void *c = fresh();
    if (s == 0) return c;
    double start = 0.0;
    if (s == 4) { /* a refused initialisation: a NaN Real parameter, or start time if there is none */
        int vr = first_real_parameter();
        double nan = NAN;
        if (vr >= 0) api->set_real(c, (const uint32_t[]){(uint32_t)vr}, 1, &nan);
        else start = NAN;
    }
    api->enter_initialization(c, start);
    if (s == 1) return c;
    int refused = api->exit_initialization(c);
    if (s == 4) {
        if (!refused) wrong(index, "initialisation with a NaN parameter or start time accepted");
        return c;
    }
    check_outputs(c, index, 1);
    steps(c, index, 3);
    if (s == 3) api->terminate(c);
    if (s == 5) api->reset(c);
    return c;
}

static void probe(void *c, long index, int s) {
    double t = 0;
    check_outputs(c, index, s == 2);
    if (api->time(c, &t) == 0) step(c, index, t, H);
    size_t size = 0;
    unsigned char *bytes = snapshot(c, &size);
    if (bytes) {
        void *state = NULL;
        if (api->deserialize(c, bytes, size, &state) == 0) api->set_state(c, state);
        if (state) api->free_state(c, &state);
        free(bytes);
    }
}

#define N_STATES 6

static long calls_cases(void) { return (long)N_STATES * api->n_functions * 2; }

static void calls_case(long index) {
    int s = (int)(index / (api->n_functions * 2)), f = (int)(index / 2 % api->n_functions), hostile = (int)(index % 2);
    void *c = in_state(s, index);
    int status = api->call(c, f, hostile);
    if (status == 100) return; /* freed */
    int stepping = s == 2 && (status == 0 || status == 2);
    probe(c, index, stepping ? 2 : -1);
    api->free_instance(c);
}

static const double T_CASES[] = {NAN, INFINITY, -INFINITY, 1e300, -1e300, -1.0, 1.0, -H, 1e-12, 0.0};
static const double H_CASES[] = {H, NAN, INFINITY, -INFINITY, 0.0, -0.0, -H, 1e300, 5e-324, 1e-300, 1e-9, 1.0};
#define N_T (sizeof T_CASES / sizeof T_CASES[0])
#define N_H (sizeof H_CASES / sizeof H_CASES[0])

static long arguments_cases(void) { return (long)(N_T * N_H); }

/* t: T_CASES relative to the instance's time (finite ones added to it), h: H_CASES */
static void arguments_case(long index) {
    void *c = in_state(2, index);
    double now = 0, dt = T_CASES[index / N_H], h = H_CASES[index % N_H];
    api->time(c, &now);
    step(c, index, isfinite(dt) && fabs(dt) < 1e100 ? now + dt : dt, h);
    steps(c, index, 2);
    api->free_instance(c);
}

static const double REALS[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 5e-324, -5e-324, 0.0, -0.0, 1e-300, 1e300,
                               2.5e-9, 0.5};
static const int32_t INTEGERS[] = {INT32_MIN, INT32_MIN + 1, -1, 0, 1, 2, 3, 1000000, INT32_MAX - 1, INT32_MAX};
static const int BOOLEANS[] = {0, 1, 2, -1};
#define LONG_STRING "0123456789012345678901234567890123456789012345678901234567890123456789"
static const char *const STRINGS[] = {"", "x", "wave", "tripod", LONG_STRING + 7, LONG_STRING + 6, LONG_STRING, NULL};
#define N_VALUES 13 /* the most of any type above */

static int n_values(ModelType type) {
    switch (type) {
    case MODEL_REAL: return (int)(sizeof REALS / sizeof REALS[0]);
    case MODEL_INTEGER: return (int)(sizeof INTEGERS / sizeof INTEGERS[0]);
    case MODEL_BOOLEAN: return api->version == 2 ? 4 : 2;
    default: return (int)(sizeof STRINGS / sizeof STRINGS[0]);
    }
}

static long values_cases(void) { return (long)N_VARIABLES * N_VALUES * 2; }

static void set_value(void *c, uint32_t vr, int k) {
    switch (MODEL_VARIABLES[vr].type) {
    case MODEL_REAL: api->set_real(c, &vr, 1, &REALS[k]); break;
    case MODEL_INTEGER: api->set_integer(c, &vr, 1, &INTEGERS[k]); break;
    case MODEL_BOOLEAN: api->set_boolean(c, &vr, 1, &BOOLEANS[k]); break;
    default: api->set_string(c, &vr, 1, &STRINGS[k]); break;
    }
}

/* variable vr, value k of its type, with (odd index) or without every Boolean input true */
static void values_case(long index) {
    uint32_t vr = (uint32_t)(index / (N_VALUES * 2));
    int k = (int)(index / 2 % N_VALUES), on = (int)(index % 2);
    const ModelVariable *v = &MODEL_VARIABLES[vr];
    if (v->causality == MODEL_OUTPUT || k >= n_values(v->type)) return;
    void *c = fresh();
    if (on) booleans_on(c);
    set_value(c, vr, k);
    api->enter_initialization(c, 0.0);
    if (api->exit_initialization(c) == 0) {
        check_outputs(c, index, 1);
        if (v->causality == MODEL_INPUT) set_value(c, vr, k);
        steps(c, index, 5);
    } else {
        check_outputs(c, index, 0);
    }
    api->free_instance(c);
}

static const unsigned char *reference;
static size_t reference_size;

/* The fuzz suite's state (Step Mode after 12 steps with every Boolean input true), made in a
 * child: false (and counted as a sanitizer report) when that child dies. */
static int make_reference(void) {
    fflush(stdout);
    fflush(stderr);
    shared->reference_size = 0;
    pid_t pid = fork();
    if (pid == 0) {
        void *c = in_state(2, -1);
        booleans_on(c);
        steps(c, -1, 12);
        size_t size = 0;
        unsigned char *bytes = snapshot(c, &size);
        api->free_instance(c);
        if (bytes && size <= sizeof shared->reference) {
            memcpy(shared->reference, bytes, size);
            shared->reference_size = size;
        }
        free(bytes);
        exit(0);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    reference = shared->reference;
    reference_size = shared->reference_size;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 && reference_size >= 8;
}

static long fuzz_cases(void) { return reference_size ? (long)reference_size + FUZZ_RANDOM : 0; }

static uint64_t mix(uint64_t x) { /* splitmix64: the deterministic mutations */
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

static void fuzz_case(long index) {
    static const unsigned char MASKS[] = {0xff, 0x01, 0x80, 0x7f, 0x10, 0x40, 0xfe, 0x08};
    unsigned char *bytes = malloc(reference_size);
    memcpy(bytes, reference, reference_size);
    if (index < (long)reference_size) {
        bytes[index] ^= MASKS[index % sizeof MASKS];
    } else {
        uint64_t r = mix((uint64_t)index);
        size_t at = (size_t)(r % (reference_size / 8)) * 8;
        double specials[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 5e-324, -1.0, 0.0, 1e300, 3.0};
        uint64_t words[] = {0x7fffffffffffffffULL, 0x8000000000000000ULL, 0xffffffffffffffffULL, 0x00000000ffffffffULL,
                            0x0101010101010101ULL, r};
        int pick = (int)((r >> 32) % 16);
        if (pick < 10) memcpy(bytes + at, &specials[pick], 8);
        else memcpy(bytes + at, &words[pick - 10], 8);
    }
    shared->mutations++;
    void *c = in_state(2, index), *state = NULL;
    if (api->deserialize(c, bytes, reference_size, &state) == 0 && api->set_state(c, state) == 0) {
        double t = 0;
        shared->accepted++;
        int stepping = api->time(c, &t) == 0 && api->do_step(c, t, H) == 0;
        check_outputs(c, index, stepping);
        steps(c, index, 3);
    }
    if (state) api->free_state(c, &state);
    api->free_instance(c);
    free(bytes);
}

typedef struct {
    const char *name;
    long (*cases)(void);
    void (*run)(long index);
} Suite;

static const Suite SUITES[] = {{"calls", calls_cases, calls_case},
                               {"arguments", arguments_cases, arguments_case},
                               {"values", values_cases, values_case},
                               {"fuzz", fuzz_cases, fuzz_case}};

/* Run one suite in children; returns 1 if anything was counted. */
static int run_suite(const Suite *suite) {
    long n = suite->cases(), start = 0, sanitizer = 0, hangs = 0;
    shared->wrong = shared->mutations = shared->accepted = 0;
    while (start < n) {
        fflush(stdout);
        fflush(stderr);
        pid_t pid = fork();
        if (pid == 0) {
            for (long i = start; i < n; i++) {
                shared->next = i;
                alarm(HANG_SECONDS);
                suite->run(i);
            }
            alarm(0);
            exit(0); /* the leak check runs here */
        }
        int status = 0;
        waitpid(pid, &status, 0);
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) break;
        if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) hangs++;
        else sanitizer++;
        fprintf(stderr, "  fmi%d %s case %ld: %s\n", api->version, suite->name, shared->next,
                WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM ? "hang" : "sanitizer report (above) or crash");
        start = shared->next + 1;
    }
    printf("%s fmi%d %s: %ld cases", MODEL_IDENTIFIER_STR, api->version, suite->name, n);
    if (suite->run == fuzz_case)
        printf(" (%ld mutations of a %zu-byte state, %ld accepted)", shared->mutations, reference_size, shared->accepted);
    printf(", %ld sanitizer reports, %ld hangs, %ld wrong values with OK\n", sanitizer, hangs, shared->wrong);
    return sanitizer || hangs || shared->wrong;
}

int main(int argc, char **argv) {
    const Api *apis[] = {&API2, &API3};
    int failed = 0;
    shared = mmap(NULL, sizeof *shared, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) return 2;
    for (int a = 0; a < 2; a++) {
        api = apis[a];
        for (size_t s = 0; s < sizeof SUITES / sizeof SUITES[0]; s++) {
            int wanted = argc < 2;
            for (int i = 1; i < argc; i++) wanted |= strcmp(argv[i], SUITES[s].name) == 0;
            if (!wanted) continue;
            if (SUITES[s].run == fuzz_case && !make_reference()) {
                printf("%s fmi%d fuzz: no state to mutate (1 sanitizer report while making it)\n", MODEL_IDENTIFIER_STR,
                       api->version);
                failed = 1;
                continue;
            }
            failed |= run_suite(&SUITES[s]);
        }
    }
    return failed;
}
