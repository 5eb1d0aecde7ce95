/* cmaster.c -- the benchmark's limit anchor: a fixed-step co-simulation master in C over the
 * native FMUs, with our master's semantics (bench/cmaster.py writes its plan from a scenario).
 *
 * Plan, one command per line (fmus in stepping order, then the rest):
 *   fmu NAME VERSION LIBRARY TOKEN RESOURCES   dlopen, instantiate (VERSION 2 or 3)
 *   init NAME START STOP                       fmi2SetupExperiment (nothing for FMI 3)
 *   param NAME R|I|B|S VR VALUE                a start value, before initialisation
 *   out NAME R|I VR                            an output read after every step: the next store slot
 *   slot                                       the next store slot, for a scheduled input
 *   start SLOT VALUE                           a scheduled input's start value
 *   link SLOT NAME R|I VR                      input VR of NAME <- store slot SLOT
 *   sched POINT NAME R|I|B VR VALUE SLOT       set at communication point POINT (SLOT: its value)
 *   record SLOT                                a recorded column: the value in store slot SLOT
 *   run gs|jacobi|jacobi0 START STOP STEP STEPS EVERY OUTFILE
 * Gauss-Seidel: each FMU sets its inputs, steps, gets its outputs, in order. Jacobi: all set,
 * then all step and get; jacobi0: the first step without sets (no initial exchange). An input
 * is set only when its value changed, as our master does. Writes the record rows as raw
 * doubles to OUTFILE and, on stdout, "load_s step_s write_s" (CLOCK_MONOTONIC). */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAX_FMUS 8
#define MAX_ITEMS 512

typedef struct {
    char name[64];
    int version;
    void *dll, *instance;
    fmi2CallbackFunctions callbacks;
    fmi2DoStepTYPE *step2;
    fmi3DoStepTYPE *step3;
    /* batched gets: store slots first_r.. (Real), first_i.. (Integer) */
    unsigned out_vr[2][MAX_ITEMS];
    int out_slot[2][MAX_ITEMS], n_out[2];
    /* batched sets of the connected inputs */
    unsigned in_vr[2][MAX_ITEMS];
    int in_slot[2][MAX_ITEMS], n_in[2], has_last;
    double in_r[MAX_ITEMS], last_r[MAX_ITEMS];
    int in_i[MAX_ITEMS], last_i[MAX_ITEMS];
    double got_r[MAX_ITEMS];
    int got_i[MAX_ITEMS];
} Fmu;

static Fmu fmus[MAX_FMUS];
static int n_fmus;
static double store[MAX_ITEMS];  /* every slot as a double (Integer and Boolean values exact) */
static int n_slots;
static int records[MAX_ITEMS], n_records;
static struct { long point; int fmu; char type; unsigned vr; char value[64]; int slot; } scheds[MAX_ITEMS];
static int n_scheds;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)env; (void)category;
    if (status > fmi2OK) fprintf(stderr, "[%s] status %d: %s\n", name, (int)status, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)category;
    if (status > fmi3OK) fprintf(stderr, "[%s] status %d: %s\n", (const char *)env, (int)status, message);
}

static void *sym(Fmu *f, const char *name) {
    void *p = dlsym(f->dll, name);
    if (!p) { fprintf(stderr, "%s: no symbol %s\n", f->name, name); exit(1); }
    return p;
}

static void check(Fmu *f, const char *what, int status) {
    if (status > 1) { fprintf(stderr, "%s: %s returned status %d\n", f->name, what, status); exit(1); }
}

static int find(const char *name) {
    for (int i = 0; i < n_fmus; i++)
        if (!strcmp(fmus[i].name, name)) return i;
    fprintf(stderr, "no fmu %s\n", name);
    exit(2);
}

static int kind(char type) { return type == 'R' ? 0 : 1; }

/* One value of type R, I, B or S set on FMU f (start values and scheduled changes). */
static void set_one(Fmu *f, char type, unsigned vr, const char *text) {
    if (f->version == 2) {
        fmi2Real r = strtod(text, NULL);
        fmi2Integer i = atoi(text);
        fmi2String s = text;
        if (type == 'R') check(f, "fmi2SetReal", ((fmi2SetRealTYPE *)sym(f, "fmi2SetReal"))(f->instance, &vr, 1, &r));
        else if (type == 'I') check(f, "fmi2SetInteger", ((fmi2SetIntegerTYPE *)sym(f, "fmi2SetInteger"))(f->instance, &vr, 1, &i));
        else if (type == 'B') check(f, "fmi2SetBoolean", ((fmi2SetBooleanTYPE *)sym(f, "fmi2SetBoolean"))(f->instance, &vr, 1, &i));
        else check(f, "fmi2SetString", ((fmi2SetStringTYPE *)sym(f, "fmi2SetString"))(f->instance, &vr, 1, &s));
    } else {
        fmi3Float64 r = strtod(text, NULL);
        fmi3Int32 i = atoi(text);
        fmi3Boolean b = atoi(text) != 0;
        fmi3String s = text;
        if (type == 'R') check(f, "fmi3SetFloat64", ((fmi3SetFloat64TYPE *)sym(f, "fmi3SetFloat64"))(f->instance, &vr, 1, &r, 1));
        else if (type == 'I') check(f, "fmi3SetInt32", ((fmi3SetInt32TYPE *)sym(f, "fmi3SetInt32"))(f->instance, &vr, 1, &i, 1));
        else if (type == 'B') check(f, "fmi3SetBoolean", ((fmi3SetBooleanTYPE *)sym(f, "fmi3SetBoolean"))(f->instance, &vr, 1, &b, 1));
        else check(f, "fmi3SetString", ((fmi3SetStringTYPE *)sym(f, "fmi3SetString"))(f->instance, &vr, 1, &s, 1));
    }
}

static void load(Fmu *f, const char *library, const char *token, const char *resources) {
    f->dll = dlopen(library, RTLD_NOW | RTLD_LOCAL);
    if (!f->dll) { fprintf(stderr, "%s: %s\n", library, dlerror()); exit(1); }
    if (f->version == 2) {
        f->callbacks.logger = logger2;
        f->callbacks.allocateMemory = calloc;
        f->callbacks.freeMemory = free;
        f->instance = ((fmi2InstantiateTYPE *)sym(f, "fmi2Instantiate"))(f->name, fmi2CoSimulation, token, resources,
                                                                          &f->callbacks, fmi2False, fmi2True);
        f->step2 = (fmi2DoStepTYPE *)sym(f, "fmi2DoStep");
    } else {
        f->instance = ((fmi3InstantiateCoSimulationTYPE *)sym(f, "fmi3InstantiateCoSimulation"))(
            f->name, token, resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, f->name, logger3, NULL);
        f->step3 = (fmi3DoStepTYPE *)sym(f, "fmi3DoStep");
    }
    if (!f->instance) { fprintf(stderr, "%s: instantiate failed\n", f->name); exit(1); }
}

static void initialise(Fmu *f, double start, double stop) {
    if (f->version == 2) {
        check(f, "fmi2SetupExperiment", ((fmi2SetupExperimentTYPE *)sym(f, "fmi2SetupExperiment"))(
            f->instance, fmi2False, 0.0, start, fmi2True, stop));
    }
}

static void enter_exit(Fmu *f, double start, double stop) {
    if (f->version == 2) {
        check(f, "fmi2EnterInitializationMode", ((fmi2EnterInitializationModeTYPE *)sym(f, "fmi2EnterInitializationMode"))(f->instance));
        check(f, "fmi2ExitInitializationMode", ((fmi2ExitInitializationModeTYPE *)sym(f, "fmi2ExitInitializationMode"))(f->instance));
    } else {
        check(f, "fmi3EnterInitializationMode", ((fmi3EnterInitializationModeTYPE *)sym(f, "fmi3EnterInitializationMode"))(
            f->instance, fmi3False, 0.0, start, fmi3True, stop));
        check(f, "fmi3ExitInitializationMode", ((fmi3ExitInitializationModeTYPE *)sym(f, "fmi3ExitInitializationMode"))(f->instance));
    }
}

/* The hot path: function pointers looked up once. */
typedef struct { void *get_r, *get_i, *set_r, *set_i; } Calls;
static Calls calls[MAX_FMUS];

static void get_outputs(int k) {
    Fmu *f = &fmus[k];
    if (f->n_out[0]) {
        int s = f->version == 2 ? ((fmi2GetRealTYPE *)calls[k].get_r)(f->instance, f->out_vr[0], f->n_out[0], f->got_r)
                                : ((fmi3GetFloat64TYPE *)calls[k].get_r)(f->instance, f->out_vr[0], f->n_out[0], f->got_r, f->n_out[0]);
        check(f, "get Real", s);
        for (int j = 0; j < f->n_out[0]; j++) store[f->out_slot[0][j]] = f->got_r[j];
    }
    if (f->n_out[1]) {
        int s = f->version == 2 ? ((fmi2GetIntegerTYPE *)calls[k].get_i)(f->instance, f->out_vr[1], f->n_out[1], f->got_i)
                                : ((fmi3GetInt32TYPE *)calls[k].get_i)(f->instance, f->out_vr[1], f->n_out[1], f->got_i, f->n_out[1]);
        check(f, "get Integer", s);
        for (int j = 0; j < f->n_out[1]; j++) store[f->out_slot[1][j]] = f->got_i[j];
    }
}

static void set_inputs(int k) {
    Fmu *f = &fmus[k];
    for (int j = 0; j < f->n_in[0]; j++) f->in_r[j] = store[f->in_slot[0][j]];
    for (int j = 0; j < f->n_in[1]; j++) f->in_i[j] = (int)store[f->in_slot[1][j]];
    if (f->n_in[0] && (!f->has_last || memcmp(f->in_r, f->last_r, f->n_in[0] * sizeof(double)))) {
        int s = f->version == 2 ? ((fmi2SetRealTYPE *)calls[k].set_r)(f->instance, f->in_vr[0], f->n_in[0], f->in_r)
                                : ((fmi3SetFloat64TYPE *)calls[k].set_r)(f->instance, f->in_vr[0], f->n_in[0], f->in_r, f->n_in[0]);
        check(f, "set Real", s);
        memcpy(f->last_r, f->in_r, f->n_in[0] * sizeof(double));
    }
    if (f->n_in[1] && (!f->has_last || memcmp(f->in_i, f->last_i, f->n_in[1] * sizeof(int)))) {
        int s = f->version == 2 ? ((fmi2SetIntegerTYPE *)calls[k].set_i)(f->instance, f->in_vr[1], f->n_in[1], f->in_i)
                                : ((fmi3SetInt32TYPE *)calls[k].set_i)(f->instance, f->in_vr[1], f->n_in[1], f->in_i, f->n_in[1]);
        check(f, "set Integer", s);
        memcpy(f->last_i, f->in_i, f->n_in[1] * sizeof(int));
    }
    f->has_last = 1;
}

static void do_step(int k, double t, double h) {
    Fmu *f = &fmus[k];
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    int s = f->version == 2 ? f->step2(f->instance, t, h, fmi2True)
                            : f->step3(f->instance, t, h, fmi3True, &event, &terminate, &early, &last);
    check(f, "doStep", s);
}

static double *rows;

static void record(long row) {
    for (int c = 0; c < n_records; c++) rows[row * n_records + c] = store[records[c]];
}

static void steps(int gs, long n0, long n1, bool skip_sets, double start, double h, long every) {
    for (long n = n0; n < n1; n++) {
        double t = start + (double)n * h;
        if (gs) {
            for (int k = 0; k < n_fmus; k++) { set_inputs(k); do_step(k, t, h); get_outputs(k); }
        } else {
            if (!skip_sets)
                for (int k = 0; k < n_fmus; k++) set_inputs(k);
            for (int k = 0; k < n_fmus; k++) { do_step(k, t, h); get_outputs(k); }
        }
        if ((n + 1) % every == 0) record((n + 1) / every);
    }
}

int main(void) {
    char line[4096];
    double t0 = now();
    while (fgets(line, sizeof line, stdin)) {
        char cmd[16], a[1024], b[1024], c[1024], d[1024], e[64];
        char type;
        int version, slot;
        unsigned vr;
        long point;
        if (sscanf(line, "%15s", cmd) != 1) continue;
        if (!strcmp(cmd, "fmu") && sscanf(line, "fmu %63s %d %1023s %1023s %1023s", a, &version, b, c, d) == 5) {
            Fmu *f = &fmus[n_fmus++];
            strcpy(f->name, a);
            f->version = version;
            load(f, b, c, d);
        } else if (!strcmp(cmd, "param") && sscanf(line, "param %63s %c %u %1023[^\n]", a, &type, &vr, b) == 4) {
            set_one(&fmus[find(a)], type, vr, b);
        } else if (!strcmp(cmd, "out") && sscanf(line, "out %63s %c %u", a, &type, &vr) == 3) {
            Fmu *f = &fmus[find(a)];
            int k = kind(type);
            f->out_vr[k][f->n_out[k]] = vr;
            f->out_slot[k][f->n_out[k]++] = n_slots++;
        } else if (!strcmp(cmd, "slot")) {
            n_slots++;
        } else if (!strcmp(cmd, "link") && sscanf(line, "link %d %63s %c %u", &slot, a, &type, &vr) == 4) {
            Fmu *f = &fmus[find(a)];
            int k = kind(type);
            f->in_vr[k][f->n_in[k]] = vr;
            f->in_slot[k][f->n_in[k]++] = slot;
        } else if (!strcmp(cmd, "sched") && sscanf(line, "sched %ld %63s %c %u %63s %d", &point, a, &type, &vr, e, &slot) == 6) {
            scheds[n_scheds].point = point;
            scheds[n_scheds].fmu = find(a);
            scheds[n_scheds].type = type;
            scheds[n_scheds].vr = vr;
            strcpy(scheds[n_scheds].value, e);
            scheds[n_scheds++].slot = slot;
        } else if (!strcmp(cmd, "init") && sscanf(line, "init %63s %1023s %1023s", a, b, c) == 3) {
            /* init NAME START STOP: setupExperiment (FMI 2), before the start values */
            initialise(&fmus[find(a)], strtod(b, NULL), strtod(c, NULL));
        } else if (!strcmp(cmd, "start") && sscanf(line, "start %d %1023s", &slot, a) == 2) {
            store[slot] = strtod(a, NULL);  /* a scheduled input's start value */
        } else if (!strcmp(cmd, "record") && sscanf(line, "record %d", &slot) == 1) {
            records[n_records++] = slot;
        } else if (!strcmp(cmd, "run")) {
            char algo[16], out[1024];
            double start, stop, h;
            long n_steps, every;
            if (sscanf(line, "run %15s %lf %lf %lf %ld %ld %1023s", algo, &start, &stop, &h, &n_steps, &every, out) != 7) {
                fprintf(stderr, "bad run line\n");
                return 2;
            }
            for (int k = 0; k < n_fmus; k++) {
                Fmu *f = &fmus[k];
                f->has_last = 0;
                enter_exit(f, start, stop);
                calls[k].get_r = sym(f, f->version == 2 ? "fmi2GetReal" : "fmi3GetFloat64");
                calls[k].get_i = sym(f, f->version == 2 ? "fmi2GetInteger" : "fmi3GetInt32");
                calls[k].set_r = sym(f, f->version == 2 ? "fmi2SetReal" : "fmi3SetFloat64");
                calls[k].set_i = sym(f, f->version == 2 ? "fmi2SetInteger" : "fmi3SetInt32");
            }
            long n_rows = n_steps / every + 1;
            rows = calloc((size_t)n_rows * n_records, sizeof(double));
            double t1 = now();
            int gs = !strcmp(algo, "gs");
            for (int k = 0; k < n_fmus; k++) get_outputs(k);
            record(0);
            long n = 0;
            if (!strcmp(algo, "jacobi0")) { steps(gs, 0, 1, true, start, h, every); n = 1; }
            for (int i = 0; i < n_scheds;) {
                long p = scheds[i].point;
                if (p > n) { steps(gs, n, p, false, start, h, every); n = p; }
                for (; i < n_scheds && scheds[i].point == p; i++) {
                    set_one(&fmus[scheds[i].fmu], scheds[i].type, scheds[i].vr, scheds[i].value);
                    store[scheds[i].slot] = strtod(scheds[i].value, NULL);
                }
                if (p % every == 0) record(p / every);
            }
            steps(gs, n, n_steps, false, start, h, every);
            double t2 = now();
            FILE *o = fopen(out, "wb");
            if (!o || fwrite(rows, sizeof(double), (size_t)n_rows * n_records, o) != (size_t)n_rows * n_records) {
                fprintf(stderr, "%s: cannot write\n", out);
                return 1;
            }
            fclose(o);
            for (int k = n_fmus - 1; k >= 0; k--) {
                Fmu *f = &fmus[k];
                if (f->version == 2) {
                    ((fmi2TerminateTYPE *)sym(f, "fmi2Terminate"))(f->instance);
                    ((fmi2FreeInstanceTYPE *)sym(f, "fmi2FreeInstance"))(f->instance);
                } else {
                    ((fmi3TerminateTYPE *)sym(f, "fmi3Terminate"))(f->instance);
                    ((fmi3FreeInstanceTYPE *)sym(f, "fmi3FreeInstance"))(f->instance);
                }
                dlclose(f->dll);
            }
            double t3 = now();
            printf("%.9f %.9f %.9f\n", t1 - t0, t2 - t1, t3 - t2);
            return 0;
        } else {
            fprintf(stderr, "bad plan line: %s", line);
            return 2;
        }
    }
    fprintf(stderr, "no run line\n");
    return 2;
}
