/* api2.c -- the harness's FMI 2.0 table (harness.h): the calls it makes, and each of the 44
 * functions of fmi2Functions.h called with benign (variant 0) or hostile (variant 1) arguments. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "harness.h"

long logged;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)name; (void)status; (void)category; (void)message;
    logged++;
}

/* The callbacks live on this function's stack only: the FMU must copy them (FMI 2.0 does not
 * promise the struct outlives fmi2Instantiate; importers pass their own locals). */
static void *instantiate(const char *name, const char *token) {
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    return fmi2Instantiate(name, fmi2CoSimulation, token, "file:///nonexistent", &callbacks, fmi2False, fmi2True);
}

static void free_instance(void *c) { fmi2FreeInstance(c); }
static int enter_initialization(void *c, double start) {
    int status = fmi2SetupExperiment(c, fmi2False, 0.0, start, fmi2False, 0.0);
    return status ? status : fmi2EnterInitializationMode(c);
}
static int exit_initialization(void *c) { return fmi2ExitInitializationMode(c); }
static int do_step(void *c, double t, double h) { return fmi2DoStep(c, t, h, fmi2True); }
static int terminate(void *c) { return fmi2Terminate(c); }
static int reset(void *c) { return fmi2Reset(c); }
static int get_real(void *c, const uint32_t vr[], size_t n, double v[]) { return fmi2GetReal(c, vr, n, v); }
static int set_real(void *c, const uint32_t vr[], size_t n, const double v[]) { return fmi2SetReal(c, vr, n, v); }
static int get_integer(void *c, const uint32_t vr[], size_t n, int32_t v[]) { return fmi2GetInteger(c, vr, n, v); }
static int set_integer(void *c, const uint32_t vr[], size_t n, const int32_t v[]) {
    return fmi2SetInteger(c, vr, n, v);
}
static int get_boolean(void *c, const uint32_t vr[], size_t n, int v[]) { return fmi2GetBoolean(c, vr, n, v); }
static int set_boolean(void *c, const uint32_t vr[], size_t n, const int v[]) { return fmi2SetBoolean(c, vr, n, v); }
static int get_string(void *c, const uint32_t vr[], size_t n, const char *v[]) { return fmi2GetString(c, vr, n, v); }
static int set_string(void *c, const uint32_t vr[], size_t n, const char *const v[]) {
    return fmi2SetString(c, vr, n, (const fmi2String *)v);
}
static int get_state(void *c, void **s) { return fmi2GetFMUstate(c, s); }
static int set_state(void *c, void *s) { return fmi2SetFMUstate(c, s); }
static int free_state(void *c, void **s) { return fmi2FreeFMUstate(c, s); }
static int state_size(void *c, void *s, size_t *n) { return fmi2SerializedFMUstateSize(c, s, n); }
static int serialize(void *c, void *s, unsigned char *b, size_t n) { return fmi2SerializeFMUstate(c, s, (fmi2Byte *)b, n); }
static int deserialize(void *c, const unsigned char *b, size_t n, void **s) {
    return fmi2DeSerializeFMUstate(c, (const fmi2Byte *)b, n, s);
}
static int time_of(void *c, double *t) { return fmi2GetRealStatus(c, fmi2LastSuccessfulTime, t); }

static const char *NAMES[] = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
    "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus",
    "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus"};
#define N_FUNCTIONS ((int)(sizeof NAMES / sizeof NAMES[0]))

static const char *function_name(int f) { return NAMES[f]; }

/* One function with benign (0) or hostile (1) arguments; 100 when it freed c. */
static int call(void *c, int f, int hostile) {
    fmi2ValueReference vr[2] = {0, hostile ? 0x7fffffffu : 1};
    fmi2Real real[2] = {0}, x[4] = {0};
    fmi2Integer integer[2] = {0}, order[2] = {1, 1};
    fmi2Boolean boolean[2] = {0}, flag = 0, flag2 = 0;
    fmi2String string[2] = {"", ""};
    const fmi2String categories[1] = {"logAll"};
    fmi2FMUstate state = NULL;
    fmi2EventInfo info;
    fmi2Status status;
    size_t size = 0;
    fmi2Byte bytes[16] = {0};
    size_t n = hostile ? 2 : 1;
    switch (f) {
    case 0: return fmi2GetTypesPlatform() ? 0 : 3;
    case 1: return fmi2GetVersion() ? 0 : 3;
    case 2: return fmi2SetDebugLogging(c, fmi2True, hostile ? 1 : 0, hostile ? categories : NULL);
    case 3: { /* a second instance: hostile arguments are refused with NULL */
        fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
        void *other = fmi2Instantiate(hostile ? "" : "other", hostile ? fmi2ModelExchange : fmi2CoSimulation,
                                      hostile ? "{not-this}" : NULL, NULL, hostile ? NULL : &callbacks, 0, 0);
        fmi2FreeInstance(other);
        return other ? 0 : 3;
    }
    case 4:
        if (hostile) { fmi2FreeInstance(NULL); return 0; }
        fmi2FreeInstance(c);
        return 100;
    case 5: return fmi2SetupExperiment(c, fmi2True, hostile ? -1.0 : 1e-6, hostile ? INFINITY : 0.0, fmi2True,
                                       hostile ? -5.0 : 10.0);
    case 6: return fmi2EnterInitializationMode(c);
    case 7: return fmi2ExitInitializationMode(c);
    case 8: return fmi2Terminate(c);
    case 9: return fmi2Reset(c);
    case 10: return fmi2GetReal(c, hostile ? NULL : vr, n, real);
    case 11: return fmi2GetInteger(c, vr, n, hostile ? NULL : integer);
    case 12: return fmi2GetBoolean(c, vr, n, boolean);
    case 13: return fmi2GetString(c, vr, n, string);
    case 14: real[0] = hostile ? NAN : 0.5; return fmi2SetReal(c, vr, n, real);
    case 15: integer[0] = hostile ? INT32_MIN : 2; return fmi2SetInteger(c, vr, n, integer);
    case 16: boolean[0] = hostile ? 255 : 1; return fmi2SetBoolean(c, vr, n, boolean);
    case 17: string[0] = hostile ? NULL : "x"; return fmi2SetString(c, vr, n, string);
    case 18:
        status = fmi2GetFMUstate(c, hostile ? NULL : &state);
        if (state) fmi2FreeFMUstate(c, &state);
        return status;
    case 19:
        if (hostile) return fmi2SetFMUstate(c, NULL);
        status = fmi2GetFMUstate(c, &state);
        if (status == fmi2OK) status = fmi2SetFMUstate(c, state);
        if (state) fmi2FreeFMUstate(c, &state);
        return status;
    case 20: return hostile ? fmi2FreeFMUstate(c, NULL) : fmi2FreeFMUstate(c, &state);
    case 21:
        if (hostile) return fmi2SerializedFMUstateSize(c, NULL, &size);
        status = fmi2GetFMUstate(c, &state);
        if (status == fmi2OK) status = fmi2SerializedFMUstateSize(c, state, &size);
        if (state) fmi2FreeFMUstate(c, &state);
        return status;
    case 22:
        status = fmi2GetFMUstate(c, &state);
        if (status == fmi2OK) status = fmi2SerializeFMUstate(c, state, hostile ? NULL : bytes, sizeof bytes);
        if (state) fmi2FreeFMUstate(c, &state);
        return status;
    case 23:
        status = fmi2DeSerializeFMUstate(c, hostile ? NULL : bytes, sizeof bytes, &state);
        if (state) fmi2FreeFMUstate(c, &state);
        return status;
    case 24: return fmi2GetDirectionalDerivative(c, vr, n, vr, n, x, x);
    case 25: return fmi2EnterEventMode(c);
    case 26: return fmi2NewDiscreteStates(c, hostile ? NULL : &info);
    case 27: return fmi2EnterContinuousTimeMode(c);
    case 28: return fmi2CompletedIntegratorStep(c, fmi2True, &flag, &flag2);
    case 29: return fmi2SetTime(c, hostile ? NAN : 1.0);
    case 30: return fmi2SetContinuousStates(c, x, hostile ? 4 : 0);
    case 31: return fmi2GetDerivatives(c, x, hostile ? 4 : 0);
    case 32: return fmi2GetEventIndicators(c, x, hostile ? 4 : 0);
    case 33: return fmi2GetContinuousStates(c, x, hostile ? 4 : 0);
    case 34: return fmi2GetNominalsOfContinuousStates(c, x, hostile ? 4 : 0);
    case 35: return fmi2SetRealInputDerivatives(c, vr, n, order, x);
    case 36: return fmi2GetRealOutputDerivatives(c, vr, n, order, x);
    case 37: {
        double t = 0.0;
        fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t);
        return fmi2DoStep(c, hostile ? t + 1.0 : t, hostile ? -1.0 : 0.01, fmi2False);
    }
    case 38: return fmi2CancelStep(c);
    case 39: return fmi2GetStatus(c, fmi2DoStepStatus, hostile ? NULL : &status);
    case 40: return fmi2GetRealStatus(c, hostile ? fmi2DoStepStatus : fmi2LastSuccessfulTime, hostile ? NULL : real);
    case 41: return fmi2GetIntegerStatus(c, fmi2DoStepStatus, hostile ? NULL : integer);
    case 42: return fmi2GetBooleanStatus(c, fmi2Terminated, hostile ? NULL : boolean);
    case 43: return fmi2GetStringStatus(c, fmi2PendingStatus, hostile ? NULL : string);
    }
    return 3;
}

const Api API2 = {2, instantiate, free_instance, enter_initialization, exit_initialization, do_step, terminate, reset,
                  get_real, set_real, get_integer, set_integer, get_boolean, set_boolean, get_string, set_string,
                  get_state, set_state, free_state, state_size, serialize, deserialize, time_of, N_FUNCTIONS, call,
                  function_name};
