/* fmi2.c -- the one FMI 2.0 co-simulation wrapper of every native obbcpg FMU.
 * The model behind it is reached only through model.h; this file is FMI 2.0: the state
 * machine, value access, logging through the importer's callbacks, FMU state. */
#include "fmi2Functions.h"
#include "instance.h"

#include <math.h>

#define INST ((Instance *)c)

static void log_fmi2(Instance *inst, int status, const char *category, const char *message) {
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    if (!logger) return;
    /* the message is a format string for the logger: escape every '%' */
    char escaped[2 * (MODEL_MESSAGE_MAX + 192)];
    size_t j = 0;
    for (size_t i = 0; message[i] && j < sizeof escaped - 2; i++) {
        if (message[i] == '%') escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    logger(inst->environment, inst->name, (fmi2Status)status, category, escaped);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    if (!c) return fmi2Error;
    INST->logging = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    void *environment = functions ? functions->componentEnvironment : NULL;
    const char *name = instanceName ? instanceName : "?";
#define REFUSE(...) do { \
        if (logger) { char m_[MODEL_MESSAGE_MAX]; snprintf(m_, sizeof m_, __VA_ARGS__); \
            logger(environment, name, fmi2Error, "logStatusError", "%s", m_); } \
        return NULL; } while (0)
    if (!instanceName || !*instanceName) REFUSE(MODEL_IDENTIFIER_STR ": fmi2Instantiate: instanceName is empty");
    if (fmuType != fmi2CoSimulation)
        REFUSE(MODEL_IDENTIFIER_STR " '%s': fmi2Instantiate: only co-simulation is supported", name);
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0)
        REFUSE(MODEL_IDENTIFIER_STR " '%s': fmi2Instantiate: GUID %s is not this FMU's %s", name,
               fmuGUID ? fmuGUID : "NULL", INSTANTIATION_TOKEN);
#undef REFUSE
    return instance_new(instanceName, log_fmi2, (void *)logger, environment, functions, sizeof *functions,
                        loggingOn != fmi2False);
}

void fmi2FreeInstance(fmi2Component c) { instance_free(INST); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!allowed(INST, "fmi2SetupExperiment", MODE_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) {
        logf_(INST, ST_ERROR, "fmi2SetupExperiment: startTime = %g: must be finite", startTime);
        return fmi2Error;
    }
    INST->s.start_time = INST->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (!allowed(INST, "fmi2EnterInitializationMode", MODE_INSTANTIATED)) return fmi2Error;
    INST->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    if (!c) return fmi2Error;
    return (fmi2Status)instance_exit_initialization(INST, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c) {
    if (!allowed(INST, "fmi2Terminate", MODE_STEP | MODE_ERROR)) return fmi2Error;
    INST->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    if (!c) return fmi2Error;
    instance_reset(INST);
    return fmi2OK;
}

/* -- values ------------------------------------------------------------------------------ */
/* The calls that move values between value[] and the model's arrays one to one
 * (TARGET = SOURCE for each i; a Boolean crosses as 0 or 1 either way). */
#define ACCESSOR(NAME, CT, TYPE, SET, TARGET, SOURCE) \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CT value[]) { \
        if (!c) return fmi2Error; \
        int status = check_access(INST, #NAME, vr, nvr, value, TYPE, SET); \
        if (status != ST_OK) return (fmi2Status)status; \
        for (size_t i = 0; i < nvr; i++) TARGET = SOURCE; \
        return fmi2OK; \
    }
ACCESSOR(fmi2GetReal, fmi2Real, MODEL_REAL, false, value[i], INST->s.values.real[vr[i]])
ACCESSOR(fmi2GetInteger, fmi2Integer, MODEL_INTEGER, false, value[i], INST->s.values.integer[vr[i]])
ACCESSOR(fmi2GetBoolean, fmi2Boolean, MODEL_BOOLEAN, false, value[i], INST->s.values.boolean[vr[i]] ? fmi2True : fmi2False)
ACCESSOR(fmi2GetString, fmi2String, MODEL_STRING, false, value[i], INST->s.values.string[vr[i]])
ACCESSOR(fmi2SetReal, const fmi2Real, MODEL_REAL, true, INST->s.values.real[vr[i]], value[i])
ACCESSOR(fmi2SetInteger, const fmi2Integer, MODEL_INTEGER, true, INST->s.values.integer[vr[i]], value[i])
ACCESSOR(fmi2SetBoolean, const fmi2Boolean, MODEL_BOOLEAN, true, INST->s.values.boolean[vr[i]], value[i] != fmi2False)

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    if (!c) return fmi2Error;
    int status = check_access(INST, "fmi2SetString", vr, nvr, value, MODEL_STRING, true);
    if (status != ST_OK) return (fmi2Status)status;
    for (size_t i = 0; i < nvr; i++)  /* lengths first: all or nothing */
        if (!value[i] || strlen(value[i]) >= MODEL_STRING_MAX) return (fmi2Status)set_string(INST, "fmi2SetString", vr[i], value[i]);
    for (size_t i = 0; i < nvr; i++) set_string(INST, "fmi2SetString", vr[i], value[i]);
    return fmi2OK;
}

/* -- FMU state --------------------------------------------------------------------------- */
static void *alloc2(Instance *inst, size_t size) {
    const fmi2CallbackFunctions *f = inst->callbacks;
    return f && f->allocateMemory ? f->allocateMemory(1, size) : calloc(1, size);
}

static void free2(Instance *inst, void *p) {
    const fmi2CallbackFunctions *f = inst->callbacks;
    if (f && f->freeMemory) f->freeMemory(p); else free(p);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (!allowed(INST, "fmi2GetFMUstate", GET_SET_MODES)) return fmi2Error;
    if (!FMUstate) { logf_(INST, ST_ERROR, "fmi2GetFMUstate: FMUstate is NULL"); return fmi2Error; }
    SavedState *saved = *FMUstate;
    if (!saved) {
        saved = alloc2(INST, sizeof *saved);
        if (!saved) { logf_(INST, ST_ERROR, "fmi2GetFMUstate: out of memory"); return fmi2Error; }
        memset(saved, 0, sizeof *saved);
    } else if (!saved_valid(INST, "fmi2GetFMUstate", saved)) {
        return fmi2Error;
    }
    saved_take(INST, saved);
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    if (!allowed(INST, "fmi2SetFMUstate", GET_SET_MODES)) return fmi2Error;
    if (!FMUstate) { logf_(INST, ST_ERROR, "fmi2SetFMUstate: FMUstate is NULL"); return fmi2Error; }
    if (!saved_check(INST, "fmi2SetFMUstate", FMUstate)) return fmi2Error;
    saved_restore(INST, FMUstate);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    if (!c) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    free2(INST, *FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    if (!allowed(INST, "fmi2SerializedFMUstateSize", GET_SET_MODES)) return fmi2Error;
    if (!FMUstate || !size) { logf_(INST, ST_ERROR, "fmi2SerializedFMUstateSize: NULL argument"); return fmi2Error; }
    *size = sizeof(SavedState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    return (fmi2Status)saved_serialize(INST, "fmi2SerializeFMUstate", FMUstate, serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    SavedState probe;
    if (saved_deserialize(INST, "fmi2DeSerializeFMUstate", serializedState, size, FMUstate, &probe) != ST_OK)
        return fmi2Error;
    SavedState *saved = *FMUstate ? *FMUstate : alloc2(INST, sizeof *saved);
    if (!saved) { logf_(INST, ST_ERROR, "fmi2DeSerializeFMUstate: out of memory"); return fmi2Error; }
    memcpy(saved, &probe, sizeof probe);
    *FMUstate = saved;
    return fmi2OK;
}

/* -- co-simulation ------------------------------------------------------------------------ */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    return (fmi2Status)instance_do_step(INST, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    if (!c) return fmi2Error;
    logf_(INST, ST_ERROR, "fmi2CancelStep: doStep never returns fmi2Pending");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    if (!c) return fmi2Error;
    logf_(INST, ST_ERROR, "fmi2GetStatus: no asynchronous step; not provided");
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (!c || !value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = INST->s.time; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (!c || !value) return fmi2Error;
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return c ? fmi2Discard : fmi2Error;
}

/* -- not provided: model exchange, derivatives (modelDescription.xml says so) ------------- */
#define NOT_PROVIDED(function) do { \
        if (c) logf_(INST, ST_ERROR, function ": not provided by this co-simulation FMU"); \
        return fmi2Error; } while (0)

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value; NOT_PROVIDED("fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value; NOT_PROVIDED("fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    NOT_PROVIDED("fmi2GetDirectionalDerivative");
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { NOT_PROVIDED("fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    (void)eventInfo; NOT_PROVIDED("fmi2NewDiscreteStates");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { NOT_PROVIDED("fmi2EnterContinuousTimeMode"); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    NOT_PROVIDED("fmi2CompletedIntegratorStep");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { (void)time; NOT_PROVIDED("fmi2SetTime"); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx; NOT_PROVIDED("fmi2SetContinuousStates");
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives; (void)nx; NOT_PROVIDED("fmi2GetDerivatives");
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators; (void)ni; NOT_PROVIDED("fmi2GetEventIndicators");
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx; NOT_PROVIDED("fmi2GetContinuousStates");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; (void)nx; NOT_PROVIDED("fmi2GetNominalsOfContinuousStates");
}
