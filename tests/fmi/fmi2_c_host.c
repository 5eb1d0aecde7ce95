/* fmi2_c_host: a plain C FMI 2.0 co-simulation host with no Python of its own.
 *   fmi2_c_host SO GUID RESOURCE_URI [CYCLES=1] [STEPS=20] [STEP=0.1]
 * Each cycle: fmi2Instantiate, setupExperiment, enter/exitInitializationMode, STEPS doSteps,
 * fmi2Terminate, fmi2FreeInstance. Then returns from main (exit handlers run).
 * Env: CHOST_DLOPEN=/path/libpython3.11.so  the host dlopens it RTLD_NOW|RTLD_GLOBAL first
 *      (the other mode is LD_PRELOAD=/path/libpython3.11.so, set by the caller).
 *      CHOST_EXPECT_FAIL=1  fmi2Instantiate returning NULL or a failing call is expected (exit 0 if so).
 * Exit: 0 ok, 1 an FMI call failed, 2 usage, 3 dlopen/dlsym failed.
 * Prints "rss_kib_per_cycle X" on stderr when CYCLES > 60 (growth after 50 warm-up cycles). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String inst, fmi2Status st, fmi2String cat, fmi2String msg, ...) {
    (void)e; va_list ap;
    fprintf(stderr, "[%s status %d %s] ", inst ? inst : "?", (int)st, cat ? cat : "");
    va_start(ap, msg); vfprintf(stderr, msg, ap); va_end(ap); fputc('\n', stderr);
}
static long rss_kib(void) {
    FILE *f = fopen("/proc/self/status", "r"); char l[256]; long v = -1;
    while (f && fgets(l, sizeof l, f)) if (!strncmp(l, "VmRSS:", 6)) { v = atol(l + 6); break; }
    if (f) fclose(f);
    return v;
}
#define LOAD(n) n##TYPE *n = (n##TYPE *)dlsym(h, #n); if (!n) { fprintf(stderr, "missing %s\n", #n); return 3; }

int main(int argc, char **argv) {
    if (argc < 4) { fprintf(stderr, "usage: fmi2_c_host SO GUID URI [CYCLES] [STEPS] [STEP]\n"); return 2; }
    int cycles = argc > 4 ? atoi(argv[4]) : 1, steps = argc > 5 ? atoi(argv[5]) : 20;
    double step = argc > 6 ? atof(argv[6]) : 0.1;
    int expect_fail = getenv("CHOST_EXPECT_FAIL") && *getenv("CHOST_EXPECT_FAIL") == '1';
    const char *pre = getenv("CHOST_DLOPEN");
    if (pre && *pre && !dlopen(pre, RTLD_NOW | RTLD_GLOBAL)) { fprintf(stderr, "host dlopen: %s\n", dlerror()); return 3; }
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!h) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate) LOAD(fmi2DoStep)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    long rss50 = 0;
    for (int k = 0; k < cycles; k++) {
        fmi2Component c = fmi2Instantiate("x", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2True);
        if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return expect_fail ? 0 : 1; }
        fmi2Status s = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        if (s <= fmi2Warning) s = fmi2EnterInitializationMode(c);
        if (s <= fmi2Warning) s = fmi2ExitInitializationMode(c);
        for (int n = 0; n < steps && s <= fmi2Warning; n++) s = fmi2DoStep(c, n * step, step, fmi2True);
        if (s > fmi2Warning) {
            fprintf(stderr, "an FMI call returned %d\n", (int)s);
            if (s != fmi2Fatal) fmi2FreeInstance(c);
            return expect_fail ? 0 : 1;
        }
        fmi2Terminate(c);
        fmi2FreeInstance(c);
        if (k == 49) rss50 = rss_kib();
    }
    if (cycles > 60) fprintf(stderr, "rss_kib_per_cycle %.3f\n", (double)(rss_kib() - rss50) / (cycles - 50));
    return expect_fail ? 1 : 0;
}
