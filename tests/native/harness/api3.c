/* api3.c -- the harness's FMI 3.0 table (harness.h): the calls it makes, and each of the 75
 * functions of fmi3Functions.h called with benign (variant 0) or hostile (variant 1) arguments. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "harness.h"
#include "model.h" /* N_VARIABLES: the value reference of the independent variable time */

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)status; (void)category; (void)message;
    logged++;
}

static void *instantiate(const char *name, const char *token) {
    return fmi3InstantiateCoSimulation(name, token, NULL, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, NULL,
                                       logger, NULL);
}

static void free_instance(void *c) { fmi3FreeInstance(c); }
static int enter_initialization(void *c, double start) {
    return fmi3EnterInitializationMode(c, fmi3False, 0.0, start, fmi3False, 0.0);
}
static int exit_initialization(void *c) { return fmi3ExitInitializationMode(c); }
static int do_step(void *c, double t, double h) {
    fmi3Boolean event, terminate, early;
    fmi3Float64 last;
    return fmi3DoStep(c, t, h, fmi3True, &event, &terminate, &early, &last);
}
static int terminate(void *c) { return fmi3Terminate(c); }
static int reset(void *c) { return fmi3Reset(c); }
static int get_real(void *c, const uint32_t vr[], size_t n, double v[]) { return fmi3GetFloat64(c, vr, n, v, n); }
static int set_real(void *c, const uint32_t vr[], size_t n, const double v[]) { return fmi3SetFloat64(c, vr, n, v, n); }
static int get_integer(void *c, const uint32_t vr[], size_t n, int32_t v[]) { return fmi3GetInt32(c, vr, n, v, n); }
static int set_integer(void *c, const uint32_t vr[], size_t n, const int32_t v[]) {
    return fmi3SetInt32(c, vr, n, v, n);
}
static int get_boolean(void *c, const uint32_t vr[], size_t n, int v[]) {
    fmi3Boolean b[64];
    if (n > 64) return 3;
    int status = fmi3GetBoolean(c, vr, n, b, n);
    for (size_t i = 0; i < n; i++) v[i] = b[i];
    return status;
}
static int set_boolean(void *c, const uint32_t vr[], size_t n, const int v[]) {
    fmi3Boolean b[64];
    if (n > 64) return 3;
    for (size_t i = 0; i < n; i++) b[i] = v[i] != 0;
    return fmi3SetBoolean(c, vr, n, b, n);
}
static int get_string(void *c, const uint32_t vr[], size_t n, const char *v[]) { return fmi3GetString(c, vr, n, v, n); }
static int set_string(void *c, const uint32_t vr[], size_t n, const char *const v[]) {
    return fmi3SetString(c, vr, n, (const fmi3String *)v, n);
}
static int get_state(void *c, void **s) { return fmi3GetFMUState(c, s); }
static int set_state(void *c, void *s) { return fmi3SetFMUState(c, s); }
static int free_state(void *c, void **s) { return fmi3FreeFMUState(c, s); }
static int state_size(void *c, void *s, size_t *n) { return fmi3SerializedFMUStateSize(c, s, n); }
static int serialize(void *c, void *s, unsigned char *b, size_t n) { return fmi3SerializeFMUState(c, s, b, n); }
static int deserialize(void *c, const unsigned char *b, size_t n, void **s) { return fmi3DeserializeFMUState(c, b, n, s); }
static int time_of(void *c, double *t) {
    const fmi3ValueReference vr = N_VARIABLES;
    return fmi3GetFloat64(c, &vr, 1, t, 1);
}

static const char *NAMES[] = {
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution", "fmi3FreeInstance", "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode", "fmi3EnterEventMode", "fmi3Terminate", "fmi3Reset", "fmi3GetFloat32",
    "fmi3GetFloat64", "fmi3GetInt8", "fmi3GetUInt8", "fmi3GetInt16", "fmi3GetUInt16", "fmi3GetInt32", "fmi3GetUInt32",
    "fmi3GetInt64", "fmi3GetUInt64", "fmi3GetBoolean", "fmi3GetString", "fmi3GetBinary", "fmi3GetClock",
    "fmi3SetFloat32", "fmi3SetFloat64", "fmi3SetInt8", "fmi3SetUInt8", "fmi3SetInt16", "fmi3SetUInt16", "fmi3SetInt32",
    "fmi3SetUInt32", "fmi3SetInt64", "fmi3SetUInt64", "fmi3SetBoolean", "fmi3SetString", "fmi3SetBinary",
    "fmi3SetClock", "fmi3GetNumberOfVariableDependencies", "fmi3GetVariableDependencies", "fmi3GetFMUState",
    "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState", "fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode", "fmi3GetIntervalDecimal", "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal", "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal", "fmi3SetShiftFraction", "fmi3EvaluateDiscreteStates", "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep", "fmi3SetTime", "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators", "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates", "fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode", "fmi3GetOutputDerivatives", "fmi3DoStep", "fmi3ActivateModelPartition"};
#define N_FUNCTIONS ((int)(sizeof NAMES / sizeof NAMES[0]))

static const char *function_name(int f) { return NAMES[f]; }

/* The typed get/set functions of other types: every one refuses; 2 values, 1 or 2 asked for. */
#define OTHER(GET, SET, CT) \
    do { CT v_[2] = {0}; return set ? SET(c, vr, n, v_, n) : GET(c, vr, n, v_, n); } while (0)

/* One function with benign (0) or hostile (1) arguments; 100 when it freed c. */
static int call(void *c, int f, int hostile) {
    fmi3ValueReference vr[2] = {0, hostile ? 0x7fffffffu : 1};
    fmi3Float64 real[2] = {0}, x[4] = {0};
    fmi3Int32 integer[2] = {0}, orders[2] = {1, 1};
    fmi3Boolean boolean[2] = {0}, flags[6] = {0};
    fmi3String string[2] = {"", ""};
    fmi3Binary binary[2] = {NULL, NULL};
    fmi3Clock clock[2] = {0};
    fmi3UInt64 counters[2] = {0}, resolutions[2] = {0};
    fmi3IntervalQualifier qualifiers[2];
    size_t sizes[2] = {0}, count = 0, indices[2] = {0};
    fmi3DependencyKind kinds[2];
    const fmi3String categories[1] = {"logAll"};
    fmi3FMUState state = NULL;
    fmi3Status status;
    fmi3Byte bytes[16] = {0};
    size_t n = hostile ? 2 : 1;
    int set = 0;
    switch (f) {
    case 0: return fmi3GetVersion() ? 0 : 3;
    case 1: return fmi3SetDebugLogging(c, fmi3True, hostile ? 1 : 0, hostile ? categories : NULL);
    case 2: { void *o = fmi3InstantiateModelExchange("me", INSTANTIATION_TOKEN, NULL, 0, 0, NULL, logger); fmi3FreeInstance(o); return o ? 0 : 3; }
    case 3: {
        void *o = fmi3InstantiateCoSimulation(hostile ? NULL : "other", hostile ? "{not-this}" : INSTANTIATION_TOKEN,
                                              NULL, 0, 0, hostile, 0, hostile ? vr : NULL, hostile ? 2 : 0, NULL,
                                              hostile ? NULL : logger, NULL);
        fmi3FreeInstance(o);
        return o ? 0 : 3;
    }
    case 4: { void *o = fmi3InstantiateScheduledExecution("se", INSTANTIATION_TOKEN, NULL, 0, 0, NULL, logger, NULL, NULL, NULL); fmi3FreeInstance(o); return o ? 0 : 3; }
    case 5:
        if (hostile) { fmi3FreeInstance(NULL); return 0; }
        fmi3FreeInstance(c);
        return 100;
    case 6: return fmi3EnterInitializationMode(c, fmi3True, hostile ? -1.0 : 1e-6, hostile ? NAN : 0.0, fmi3True,
                                               hostile ? -1.0 : 10.0);
    case 7: return fmi3ExitInitializationMode(c);
    case 8: return fmi3EnterEventMode(c);
    case 9: return fmi3Terminate(c);
    case 10: return fmi3Reset(c);
    case 11: OTHER(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32);
    case 12: return fmi3GetFloat64(c, vr, n, hostile ? NULL : real, n);
    case 13: OTHER(fmi3GetInt8, fmi3SetInt8, fmi3Int8);
    case 14: OTHER(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8);
    case 15: OTHER(fmi3GetInt16, fmi3SetInt16, fmi3Int16);
    case 16: OTHER(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16);
    case 17: return fmi3GetInt32(c, vr, n, integer, hostile ? 1 : n);
    case 18: OTHER(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32);
    case 19: OTHER(fmi3GetInt64, fmi3SetInt64, fmi3Int64);
    case 20: OTHER(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64);
    case 21: return fmi3GetBoolean(c, vr, n, boolean, n);
    case 22: return fmi3GetString(c, vr, n, string, n);
    case 23: return fmi3GetBinary(c, vr, n, sizes, binary, n);
    case 24: return fmi3GetClock(c, vr, n, clock);
    case 25: set = 1; OTHER(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32);
    case 26: real[0] = hostile ? INFINITY : 0.5; return fmi3SetFloat64(c, vr, n, real, n);
    case 27: set = 1; OTHER(fmi3GetInt8, fmi3SetInt8, fmi3Int8);
    case 28: set = 1; OTHER(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8);
    case 29: set = 1; OTHER(fmi3GetInt16, fmi3SetInt16, fmi3Int16);
    case 30: set = 1; OTHER(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16);
    case 31: integer[0] = hostile ? INT32_MAX : 2; return fmi3SetInt32(c, vr, n, integer, n);
    case 32: set = 1; OTHER(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32);
    case 33: set = 1; OTHER(fmi3GetInt64, fmi3SetInt64, fmi3Int64);
    case 34: set = 1; OTHER(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64);
    case 35: boolean[0] = 1; return fmi3SetBoolean(c, vr, n, boolean, hostile ? 0 : n);
    case 36: string[0] = hostile ? NULL : "x"; return fmi3SetString(c, vr, n, string, n);
    case 37: return fmi3SetBinary(c, vr, n, sizes, (const fmi3Binary *)binary, n);
    case 38: return fmi3SetClock(c, vr, n, clock);
    case 39: return fmi3GetNumberOfVariableDependencies(c, vr[0], hostile ? NULL : &count);
    case 40: return fmi3GetVariableDependencies(c, vr[0], indices, vr, indices, kinds, n);
    case 41:
        status = fmi3GetFMUState(c, hostile ? NULL : &state);
        if (state) fmi3FreeFMUState(c, &state);
        return status;
    case 42:
        if (hostile) return fmi3SetFMUState(c, NULL);
        status = fmi3GetFMUState(c, &state);
        if (status == fmi3OK) status = fmi3SetFMUState(c, state);
        if (state) fmi3FreeFMUState(c, &state);
        return status;
    case 43: return hostile ? fmi3FreeFMUState(c, NULL) : fmi3FreeFMUState(c, &state);
    case 44:
        if (hostile) return fmi3SerializedFMUStateSize(c, NULL, &count);
        status = fmi3GetFMUState(c, &state);
        if (status == fmi3OK) status = fmi3SerializedFMUStateSize(c, state, &count);
        if (state) fmi3FreeFMUState(c, &state);
        return status;
    case 45:
        status = fmi3GetFMUState(c, &state);
        if (status == fmi3OK) status = fmi3SerializeFMUState(c, state, hostile ? NULL : bytes, sizeof bytes);
        if (state) fmi3FreeFMUState(c, &state);
        return status;
    case 46:
        status = fmi3DeserializeFMUState(c, hostile ? NULL : bytes, sizeof bytes, &state);
        if (state) fmi3FreeFMUState(c, &state);
        return status;
    case 47: return fmi3GetDirectionalDerivative(c, vr, n, vr, n, x, n, x, n);
    case 48: return fmi3GetAdjointDerivative(c, vr, n, vr, n, x, n, x, n);
    case 49: return fmi3EnterConfigurationMode(c);
    case 50: return fmi3ExitConfigurationMode(c);
    case 51: return fmi3GetIntervalDecimal(c, vr, n, x, qualifiers);
    case 52: return fmi3GetIntervalFraction(c, vr, n, counters, resolutions, qualifiers);
    case 53: return fmi3GetShiftDecimal(c, vr, n, x);
    case 54: return fmi3GetShiftFraction(c, vr, n, counters, resolutions);
    case 55: return fmi3SetIntervalDecimal(c, vr, n, x);
    case 56: return fmi3SetIntervalFraction(c, vr, n, counters, resolutions);
    case 57: return fmi3SetShiftDecimal(c, vr, n, x);
    case 58: return fmi3SetShiftFraction(c, vr, n, counters, resolutions);
    case 59: return fmi3EvaluateDiscreteStates(c);
    case 60: return fmi3UpdateDiscreteStates(c, flags, flags + 1, flags + 2, flags + 3, flags + 4, x);
    case 61: return fmi3EnterContinuousTimeMode(c);
    case 62: return fmi3CompletedIntegratorStep(c, fmi3True, flags, flags + 1);
    case 63: return fmi3SetTime(c, hostile ? NAN : 1.0);
    case 64: return fmi3SetContinuousStates(c, x, hostile ? 4 : 0);
    case 65: return fmi3GetContinuousStateDerivatives(c, x, hostile ? 4 : 0);
    case 66: return fmi3GetEventIndicators(c, x, hostile ? 4 : 0);
    case 67: return fmi3GetContinuousStates(c, x, hostile ? 4 : 0);
    case 68: return fmi3GetNominalsOfContinuousStates(c, x, hostile ? 4 : 0);
    case 69: return fmi3GetNumberOfEventIndicators(c, hostile ? NULL : &count);
    case 70: return fmi3GetNumberOfContinuousStates(c, hostile ? NULL : &count);
    case 71: return fmi3EnterStepMode(c);
    case 72: return fmi3GetOutputDerivatives(c, vr, n, orders, x, n);
    case 73: {
        double t = 0.0;
        time_of(c, &t);
        return fmi3DoStep(c, hostile ? t - 1.0 : t, hostile ? 0.0 : 0.01, fmi3False, flags, flags + 1,
                          hostile ? NULL : flags + 2, hostile ? NULL : x);
    }
    case 74: return fmi3ActivateModelPartition(c, vr[0], hostile ? NAN : 0.0);
    }
    return 3;
}

const Api API3 = {3, instantiate, free_instance, enter_initialization, exit_initialization, do_step, terminate, reset,
                  get_real, set_real, get_integer, set_integer, get_boolean, set_boolean, get_string, set_string,
                  get_state, set_state, free_state, state_size, serialize, deserialize, time_of, N_FUNCTIONS, call,
                  function_name};
