/* host.c -- a minimal FMI 2.0 / 3.0 co-simulation importer in C, for the native FMU tests.
 * No Python anywhere: it dlopens the FMUs' binaries and calls the standard functions.
 *
 * It reads a plan (one command per line) on stdin:
 *   fmu NAME VERSION LIBRARY TOKEN        load and instantiate (VERSION 2 or 3)
 *   set NAME R|I|B|S VR VALUE             a start value (before initialisation)
 *   connect SRC VR DST VR                 Real output -> Real input, Gauss-Seidel in fmu order
 *   record NAME R|I VR                    a column of the output CSV
 *   run START STOP STEP                   initialise all, step, print "time,columns..." per point
 *   cycles NAME N                         N x (instantiate, initialise, 10 steps, free) of NAME's binary
 * Prints the CSV on stdout; exits 1 on the first status other than OK (named on stderr). */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define MAX_FMUS 8
#define MAX_ITEMS 256

typedef struct {
    char name[64], token[128], library[1024];
    int version;
    void *dll;
    void *instance;
    fmi2CallbackFunctions callbacks;
} Fmu;

static Fmu fmus[MAX_FMUS];
static int n_fmus;
static struct { int fmu; char type; unsigned vr; char value[256]; } sets[MAX_ITEMS];
static int n_sets;
static struct { int src; unsigned src_vr; int dst; unsigned dst_vr; } links[MAX_ITEMS];
static int n_links;
static struct { int fmu; char type; unsigned vr; } records[MAX_ITEMS];
static int n_records;

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)env; (void)category;
    fprintf(stderr, "[%s] status %d: %s\n", name, (int)status, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)category;
    fprintf(stderr, "[%s] status %d: %s\n", (const char *)env, (int)status, message);
}

static void *sym(Fmu *f, const char *name) {
    void *p = dlsym(f->dll, name);
    if (!p) { fprintf(stderr, "%s: no symbol %s\n", f->name, name); exit(1); }
    return p;
}

static void check(Fmu *f, const char *what, int status) {
    if (status != 0) { fprintf(stderr, "%s: %s returned status %d\n", f->name, what, status); exit(1); }
}

#define F2(f, name) ((name##TYPE *)sym(f, #name))
#define F3(f, name) ((name##TYPE *)sym(f, #name))

static void instantiate(Fmu *f) {
    if (f->version == 2) {
        f->callbacks.logger = logger2;
        f->callbacks.allocateMemory = calloc;
        f->callbacks.freeMemory = free;
        f->instance = F2(f, fmi2Instantiate)(f->name, fmi2CoSimulation, f->token, "file:///nonexistent",
                                             &f->callbacks, fmi2False, fmi2False);
    } else {
        f->instance = F3(f, fmi3InstantiateCoSimulation)(f->name, f->token, NULL, fmi3False, fmi3False, fmi3False,
                                                         fmi3False, NULL, 0, f->name, logger3, NULL);
    }
    if (!f->instance) { fprintf(stderr, "%s: instantiation failed\n", f->name); exit(1); }
}

static void free_instance(Fmu *f) {
    if (f->version == 2) F2(f, fmi2FreeInstance)(f->instance);
    else F3(f, fmi3FreeInstance)(f->instance);
    f->instance = NULL;
}

static void set_value(Fmu *f, char type, unsigned vr, const char *text) {
    const fmi2ValueReference vr2[1] = {vr};
    const fmi3ValueReference vr3[1] = {vr};
    if (type == 'R') {
        double x = strtod(text, NULL);
        check(f, "set Real", f->version == 2 ? F2(f, fmi2SetReal)(f->instance, vr2, 1, &x)
                                             : F3(f, fmi3SetFloat64)(f->instance, vr3, 1, &x, 1));
    } else if (type == 'I') {
        int x = atoi(text);
        check(f, "set Integer", f->version == 2 ? F2(f, fmi2SetInteger)(f->instance, vr2, 1, &x)
                                                : F3(f, fmi3SetInt32)(f->instance, vr3, 1, &x, 1));
    } else if (type == 'B') {
        bool on = strcmp(text, "true") == 0 || strcmp(text, "1") == 0;
        fmi2Boolean b2 = on;
        fmi3Boolean b3 = on;
        check(f, "set Boolean", f->version == 2 ? F2(f, fmi2SetBoolean)(f->instance, vr2, 1, &b2)
                                                : F3(f, fmi3SetBoolean)(f->instance, vr3, 1, &b3, 1));
    } else {
        fmi2String s2[1] = {text};
        fmi3String s3[1] = {text};
        check(f, "set String", f->version == 2 ? F2(f, fmi2SetString)(f->instance, vr2, 1, s2)
                                               : F3(f, fmi3SetString)(f->instance, vr3, 1, s3, 1));
    }
}

static double get_value(Fmu *f, char type, unsigned vr) {
    const fmi2ValueReference vr2[1] = {vr};
    const fmi3ValueReference vr3[1] = {vr};
    if (type == 'R') {
        double x = 0;
        check(f, "get Real", f->version == 2 ? F2(f, fmi2GetReal)(f->instance, vr2, 1, &x)
                                             : F3(f, fmi3GetFloat64)(f->instance, vr3, 1, &x, 1));
        return x;
    }
    int x = 0;
    check(f, "get Integer", f->version == 2 ? F2(f, fmi2GetInteger)(f->instance, vr2, 1, &x)
                                            : F3(f, fmi3GetInt32)(f->instance, vr3, 1, &x, 1));
    return x;
}

static void initialise(int i, double start, double stop) {
    Fmu *f = &fmus[i];
    for (int k = 0; k < n_sets; k++)
        if (sets[k].fmu == i) set_value(f, sets[k].type, sets[k].vr, sets[k].value);
    if (f->version == 2) {
        check(f, "fmi2SetupExperiment", F2(f, fmi2SetupExperiment)(f->instance, fmi2False, 0, start, fmi2True, stop));
        check(f, "fmi2EnterInitializationMode", F2(f, fmi2EnterInitializationMode)(f->instance));
        check(f, "fmi2ExitInitializationMode", F2(f, fmi2ExitInitializationMode)(f->instance));
    } else {
        check(f, "fmi3EnterInitializationMode",
              F3(f, fmi3EnterInitializationMode)(f->instance, fmi3False, 0, start, fmi3True, stop));
        check(f, "fmi3ExitInitializationMode", F3(f, fmi3ExitInitializationMode)(f->instance));
    }
}

static void step(Fmu *f, double t, double h) {
    if (f->version == 2) {
        check(f, "fmi2DoStep", F2(f, fmi2DoStep)(f->instance, t, h, fmi2True));
    } else {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        check(f, "fmi3DoStep", F3(f, fmi3DoStep)(f->instance, t, h, fmi3True, &event, &terminate, &early, &last));
    }
}

static void terminate(Fmu *f) {
    check(f, "terminate", f->version == 2 ? F2(f, fmi2Terminate)(f->instance) : F3(f, fmi3Terminate)(f->instance));
}

static int find(const char *name) {
    for (int i = 0; i < n_fmus; i++)
        if (strcmp(fmus[i].name, name) == 0) return i;
    fprintf(stderr, "no fmu %s\n", name);
    exit(1);
}

static void print_row(double t) {
    printf("%.17g", t);
    for (int k = 0; k < n_records; k++)
        printf(",%.17g", get_value(&fmus[records[k].fmu], records[k].type, records[k].vr));
    printf("\n");
}

static void run(double start, double stop, double h) {
    for (int i = 0; i < n_fmus; i++) initialise(i, start, stop);
    long n = (long)((stop - start) / h + 0.5);
    print_row(start);
    for (long k = 0; k < n; k++) {
        double t = start + k * h;
        for (int i = 0; i < n_fmus; i++) {
            for (int l = 0; l < n_links; l++)
                if (links[l].dst == i) {
                    char text[64];
                    snprintf(text, sizeof text, "%.17g", get_value(&fmus[links[l].src], 'R', links[l].src_vr));
                    set_value(&fmus[i], 'R', links[l].dst_vr, text);
                }
            step(&fmus[i], t, h);
        }
        print_row(start + (k + 1) * h);
    }
    for (int i = 0; i < n_fmus; i++) { terminate(&fmus[i]); free_instance(&fmus[i]); }
}

static void cycles(int i, long n) {
    Fmu *f = &fmus[i];
    free_instance(f);
    for (long c = 0; c < n; c++) {
        instantiate(f);
        initialise(i, 0.0, 1.0);
        for (int k = 0; k < 10; k++) step(f, k * 0.01, 0.01);
        terminate(f);
        free_instance(f);
    }
    printf("cycles %ld\n", n);
}

int main(void) {
    char line[2048];
    while (fgets(line, sizeof line, stdin)) {
        char a[1024], b[1024], c[1024], d[1024], e[1024];
        if (sscanf(line, "fmu %63s %1023s %1023s %127s", a, b, c, d) == 4) {
            Fmu *f = &fmus[n_fmus++];
            strcpy(f->name, a); f->version = atoi(b); strcpy(f->library, c); strcpy(f->token, d);
            f->dll = dlopen(f->library, RTLD_NOW | RTLD_LOCAL);
            if (!f->dll) { fprintf(stderr, "dlopen %s: %s\n", f->library, dlerror()); return 1; }
            instantiate(f);
        } else if (sscanf(line, "set %63s %1s %1023s %1023[^\n]", a, b, c, d) == 4) {
            sets[n_sets].fmu = find(a); sets[n_sets].type = b[0]; sets[n_sets].vr = (unsigned)atoi(c);
            snprintf(sets[n_sets].value, sizeof sets[n_sets].value, "%s", d); n_sets++;
        } else if (sscanf(line, "connect %63s %1023s %63s %1023s", a, b, c, d) == 4) {
            links[n_links].src = find(a); links[n_links].src_vr = (unsigned)atoi(b);
            links[n_links].dst = find(c); links[n_links].dst_vr = (unsigned)atoi(d); n_links++;
        } else if (sscanf(line, "record %63s %1s %1023s", a, b, c) == 3) {
            records[n_records].fmu = find(a); records[n_records].type = b[0];
            records[n_records].vr = (unsigned)atoi(c); n_records++;
        } else if (sscanf(line, "run %1023s %1023s %1023s", a, b, c) == 3) {
            run(strtod(a, NULL), strtod(b, NULL), strtod(c, NULL));
        } else if (sscanf(line, "cycles %63s %1023s", a, b) == 2) {
            cycles(find(a), atol(b));
        } else if (line[0] != '\n' && line[0] != '#') {
            (void)e;
            fprintf(stderr, "bad plan line: %s", line);
            return 1;
        }
    }
    for (int i = 0; i < n_fmus; i++) {
        if (fmus[i].instance) free_instance(&fmus[i]);
        dlclose(fmus[i].dll);
    }
    return 0;
}
