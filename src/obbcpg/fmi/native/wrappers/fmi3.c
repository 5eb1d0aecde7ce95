/* fmi3.c -- the one FMI 3.0 co-simulation wrapper of every native obbcpg FMU.
 * The model behind it is reached only through model.h. Reals are Float64, Integers
 * Int32, Booleans and Strings as such; no clocks, no event mode, no early return. */
#include "fmi3Functions.h"
#include "instance.h"

#include <math.h>

/* The independent variable time (modelDescription.xml) has the value reference after the last
 * declared variable. */
#define MODEL_TIME_VR N_VARIABLES

#define INST ((Instance *)instance)

static void log_fmi3(Instance *inst, int status, const char *category, const char *message) {
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)inst->logger;
    if (logger) logger(inst->environment, (fmi3Status)status, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories; (void)categories;
    if (!instance) return fmi3Error;
    INST->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    const char *name = instanceName ? instanceName : "?";
#define REFUSE(...) do { \
        if (logMessage) { char m_[MODEL_MESSAGE_MAX]; snprintf(m_, sizeof m_, __VA_ARGS__); \
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", m_); } \
        return NULL; } while (0)
    if (!instanceName || !*instanceName) REFUSE(MODEL_IDENTIFIER_STR ": fmi3InstantiateCoSimulation: instanceName is empty");
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0)
        REFUSE(MODEL_IDENTIFIER_STR " '%s': fmi3InstantiateCoSimulation: instantiationToken %s is not this FMU's %s",
               name, instantiationToken ? instantiationToken : "NULL", INSTANTIATION_TOKEN);
    if (eventModeUsed) REFUSE(MODEL_IDENTIFIER_STR " '%s': fmi3InstantiateCoSimulation: event mode is not supported", name);
    if (nRequiredIntermediateVariables > 0)
        REFUSE(MODEL_IDENTIFIER_STR " '%s': fmi3InstantiateCoSimulation: no intermediate variables are provided", name);
#undef REFUSE
    Instance *inst = instance_new(instanceName, log_fmi3, (void *)logMessage, instanceEnvironment, NULL, 0, loggingOn);
    if (inst) inst->time_variable = true; /* MODEL_TIME_VR */
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   MODEL_IDENTIFIER_STR ": fmi3InstantiateModelExchange: only co-simulation is supported");
    (void)instanceName;
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   MODEL_IDENTIFIER_STR ": fmi3InstantiateScheduledExecution: only co-simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { instance_free(INST); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!allowed(INST, "fmi3EnterInitializationMode", MODE_INSTANTIATED)) return fmi3Error;
    if (!isfinite(startTime)) {
        logf_(INST, ST_ERROR, "fmi3EnterInitializationMode: startTime = %g: must be finite", startTime);
        return fmi3Error;
    }
    INST->s.start_time = INST->s.time = startTime;
    INST->mode = MODE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    if (!instance) return fmi3Error;
    return (fmi3Status)instance_exit_initialization(INST, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    if (!allowed(INST, "fmi3Terminate", MODE_STEP | MODE_ERROR)) return fmi3Error;
    INST->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    if (!instance) return fmi3Error;
    instance_reset(INST);
    return fmi3OK;
}

/* -- values ------------------------------------------------------------------------------ */
static bool check_count(Instance *inst, const char *function, size_t nValueReferences, size_t nValues) {
    if (nValues == nValueReferences) return true;
    logf_(inst, ST_ERROR, "%s: nValues = %zu, expected %zu (all variables are scalars)", function, nValues,
          nValueReferences);
    return false;
}

#define ACCESS(function, type, set) \
    if (!instance) return fmi3Error; \
    if (!check_count(INST, function, nValueReferences, nValues)) return fmi3Error; \
    { int status_ = check_access(INST, function, valueReferences, nValueReferences, values, type, set); \
      if (status_ != ST_OK) return (fmi3Status)status_; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    ACCESS("fmi3GetFloat64", MODEL_REAL, false)
    for (size_t i = 0; i < nValueReferences; i++)
        values[i] = valueReferences[i] == MODEL_TIME_VR ? INST->s.time : INST->s.values.real[valueReferences[i]];
    return fmi3OK;
}

/* The calls that move values between values[] and the model's arrays one to one. */
#define GETTER(NAME, CT, TYPE, FIELD) \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    CT values[], size_t nValues) { \
        ACCESS(#NAME, TYPE, false) \
        for (size_t i = 0; i < nValueReferences; i++) values[i] = INST->s.values.FIELD[valueReferences[i]]; \
        return fmi3OK; \
    }
#define SETTER(NAME, CT, TYPE, FIELD) \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    const CT values[], size_t nValues) { \
        ACCESS(#NAME, TYPE, true) \
        for (size_t i = 0; i < nValueReferences; i++) INST->s.values.FIELD[valueReferences[i]] = values[i]; \
        return fmi3OK; \
    }
GETTER(fmi3GetInt32, fmi3Int32, MODEL_INTEGER, integer)
GETTER(fmi3GetBoolean, fmi3Boolean, MODEL_BOOLEAN, boolean)
GETTER(fmi3GetString, fmi3String, MODEL_STRING, string)
SETTER(fmi3SetFloat64, fmi3Float64, MODEL_REAL, real)
SETTER(fmi3SetInt32, fmi3Int32, MODEL_INTEGER, integer)
SETTER(fmi3SetBoolean, fmi3Boolean, MODEL_BOOLEAN, boolean)

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const fmi3String values[], size_t nValues) {
    ACCESS("fmi3SetString", MODEL_STRING, true)
    for (size_t i = 0; i < nValueReferences; i++)  /* lengths first: all or nothing */
        if (!values[i] || strlen(values[i]) >= MODEL_STRING_MAX)
            return (fmi3Status)set_string(INST, "fmi3SetString", valueReferences[i], values[i]);
    for (size_t i = 0; i < nValueReferences; i++) set_string(INST, "fmi3SetString", valueReferences[i], values[i]);
    return fmi3OK;
}

/* Types this FMU has no variable of: every vr is refused, naming what it is. */
static fmi3Status no_such_type(fmi3Instance instance, const char *function, const char *type,
                               const fmi3ValueReference valueReferences[], size_t nValueReferences) {
    if (!instance) return fmi3Error;
    if (nValueReferences == 0) return fmi3OK;
    uint32_t vr = valueReferences ? valueReferences[0] : 0;
    if (vr < N_VARIABLES)
        logf_(INST, ST_ERROR, "%s: %s (value reference %u) is a %s, not a %s", function, MODEL_VARIABLES[vr].name,
              (unsigned)vr, type_name(MODEL_VARIABLES[vr].type), type);
    else
        logf_(INST, ST_ERROR, "%s: no variable has value reference %u; this FMU has no %s variables", function,
              (unsigned)vr, type);
    return fmi3Error;
}

#define OTHER_TYPE(T, CT) \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                          CT values[], size_t nValues) { \
        (void)values; (void)nValues; \
        return no_such_type(instance, "fmi3Get" #T, #T, valueReferences, nValueReferences); } \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                          const CT values[], size_t nValues) { \
        (void)values; (void)nValues; \
        return no_such_type(instance, "fmi3Set" #T, #T, valueReferences, nValueReferences); }

OTHER_TYPE(Float32, fmi3Float32)
OTHER_TYPE(Int8, fmi3Int8)
OTHER_TYPE(UInt8, fmi3UInt8)
OTHER_TYPE(Int16, fmi3Int16)
OTHER_TYPE(UInt16, fmi3UInt16)
OTHER_TYPE(UInt32, fmi3UInt32)
OTHER_TYPE(Int64, fmi3Int64)
OTHER_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", "Binary", valueReferences, nValueReferences);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", "Binary", valueReferences, nValueReferences);
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    (void)values;
    return no_such_type(instance, "fmi3GetClock", "Clock", valueReferences, nValueReferences);
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    (void)values;
    return no_such_type(instance, "fmi3SetClock", "Clock", valueReferences, nValueReferences);
}

/* -- FMU state --------------------------------------------------------------------------- */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!allowed(INST, "fmi3GetFMUState", GET_SET_MODES)) return fmi3Error;
    if (!FMUState) { logf_(INST, ST_ERROR, "fmi3GetFMUState: FMUState is NULL"); return fmi3Error; }
    SavedState *saved = *FMUState;
    if (!saved) {
        saved = calloc(1, sizeof *saved);
        if (!saved) { logf_(INST, ST_ERROR, "fmi3GetFMUState: out of memory"); return fmi3Error; }
    } else if (!saved_valid(INST, "fmi3GetFMUState", saved)) {
        return fmi3Error;
    }
    saved_take(INST, saved);
    *FMUState = saved;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    if (!allowed(INST, "fmi3SetFMUState", GET_SET_MODES)) return fmi3Error;
    if (!FMUState) { logf_(INST, ST_ERROR, "fmi3SetFMUState: FMUState is NULL"); return fmi3Error; }
    if (!saved_check(INST, "fmi3SetFMUState", FMUState)) return fmi3Error;
    saved_restore(INST, FMUState);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    if (!instance) return fmi3Error;
    if (!FMUState || !*FMUState) return fmi3OK;
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    if (!allowed(INST, "fmi3SerializedFMUStateSize", GET_SET_MODES)) return fmi3Error;
    if (!FMUState || !size) { logf_(INST, ST_ERROR, "fmi3SerializedFMUStateSize: NULL argument"); return fmi3Error; }
    *size = sizeof(SavedState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    return (fmi3Status)saved_serialize(INST, "fmi3SerializeFMUState", FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    SavedState probe;
    if (saved_deserialize(INST, "fmi3DeserializeFMUState", serializedState, size, FMUState, &probe) != ST_OK)
        return fmi3Error;
    SavedState *saved = *FMUState ? *FMUState : calloc(1, sizeof *saved);
    if (!saved) { logf_(INST, ST_ERROR, "fmi3DeserializeFMUState: out of memory"); return fmi3Error; }
    memcpy(saved, &probe, sizeof probe);
    *FMUState = saved;
    return fmi3OK;
}

/* -- co-simulation ------------------------------------------------------------------------ */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    if (!instance) return fmi3Error;
    logf_(INST, ST_ERROR, "fmi3EnterStepMode: no event mode; ExitInitializationMode enters Step Mode");
    return fmi3Error;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!instance) return fmi3Error;
    int status = instance_do_step(INST, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = status == ST_OK ? currentCommunicationPoint + communicationStepSize
                                                                  : currentCommunicationPoint;
    return (fmi3Status)status;
}

/* -- not provided: model exchange, scheduled execution, clocks, derivatives ---------------- */
#define NOT_PROVIDED(function) do { \
        if (instance) logf_(INST, ST_ERROR, function ": not provided by this co-simulation FMU"); \
        return fmi3Error; } while (0)

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterEventMode"); }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies; NOT_PROVIDED("fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies; NOT_PROVIDED("fmi3GetVariableDependencies");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity; NOT_PROVIDED("fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity; NOT_PROVIDED("fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { NOT_PROVIDED("fmi3ExitConfigurationMode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    NOT_PROVIDED("fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers;
    NOT_PROVIDED("fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts; NOT_PROVIDED("fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED("fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; NOT_PROVIDED("fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED("fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts; NOT_PROVIDED("fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED("fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { NOT_PROVIDED("fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    NOT_PROVIDED("fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { NOT_PROVIDED("fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    NOT_PROVIDED("fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { (void)time; NOT_PROVIDED("fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates; NOT_PROVIDED("fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    (void)derivatives; (void)nContinuousStates; NOT_PROVIDED("fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)eventIndicators; (void)nEventIndicators; NOT_PROVIDED("fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates; NOT_PROVIDED("fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    (void)nominals; (void)nContinuousStates; NOT_PROVIDED("fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators; NOT_PROVIDED("fmi3GetNumberOfEventIndicators");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates; NOT_PROVIDED("fmi3GetNumberOfContinuousStates");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    NOT_PROVIDED("fmi3GetOutputDerivatives");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime; NOT_PROVIDED("fmi3ActivateModelPartition");
}
