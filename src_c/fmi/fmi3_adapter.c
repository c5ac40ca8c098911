/* FMI 3.0 co-simulation adapter: maps the FMI 3.0 API onto the instance model (fmu_instance.h).
 * Every function of fmi3Functions.h is exported (importers resolve them all); those a co-simulation FMU
 * without clocks or model exchange does not support return fmi3Error with a logged reason.
 *
 * Event mode (hasEventMode = true): an importer that instantiates with eventModeUsed = true gets Event Mode
 * after fmi3ExitInitializationMode and at every fmi3EnterEventMode; there fmi3UpdateDiscreteStates takes the
 * model's actions due now (a controller's sample or pulse edge, with the inputs just set) and returns the
 * model's next time event (nextEventTimeDefined / nextEventTime, from model_next_event_time). With
 * earlyReturnAllowed = true as well, fmi3DoStep stops at a time event inside the step (earlyReturn,
 * eventHandlingNeeded, lastSuccessfulTime = the event; mightReturnEarlyFromDoStep = true); without it the
 * step is taken whole and eventHandlingNeeded says whether a time event falls on its end. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_instance.h"

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Fmi3Env;

static void log_trampoline(void *e, const char *name, FmuStatus st, const char *cat, const char *msg) {
    (void)name;
    const Fmi3Env *env = (const Fmi3Env *)e;
    if (env == NULL || env->log == NULL) return;
    env->log(env->env, (fmi3Status)st, cat, msg);
}

#define INST(c) ((Instance *)(c))
#define GUARD(c, fn)                                                                                                 \
    do {                                                                                                             \
        if ((c) == NULL) return fmi3Error;                                                                           \
        if (fmu_log_on(INST(c), LOG_CALLS)) fmu_log_call(INST(c), fn);                                                \
    } while (0)

/* GetFloat64 and SetFloat64, the calls of a master's inner loop: the NULL check and the counts, then a tail
 * call. Logging the call (logCalls on) goes through a cold function that logs and makes the same call, so the
 * common path saves no register (GUARD's call of fmu_log_call would keep the arguments across it). */
static int check_counts(Instance *in, const char *fn, size_t nvr, size_t nvalues);

static FMU_COLD fmi3Status get_float64_logged(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                              fmi3Float64 values[], size_t nValues) {
    fmu_log_call(INST(instance), "fmi3GetFloat64");
    if (!check_counts(INST(instance), "fmi3GetFloat64", nvr, nValues)) return fmi3Error;
    return (fmi3Status)fmu_get(INST(instance), "fmi3GetFloat64", VT_REAL, vr, nvr, values);
}

static FMU_COLD fmi3Status set_float64_logged(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                              const fmi3Float64 values[], size_t nValues) {
    fmu_log_call(INST(instance), "fmi3SetFloat64");
    if (!check_counts(INST(instance), "fmi3SetFloat64", nvr, nValues)) return fmi3Error;
    return (fmi3Status)fmu_set(INST(instance), "fmi3SetFloat64", VT_REAL, vr, nvr, values);
}

static fmi3Status unsupported(fmi3Instance instance, const char *fn) {
    if (instance == NULL) return fmi3Error;
    return (fmi3Status)fmu_unsupported(INST(instance), fn);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    GUARD(instance, "fmi3SetDebugLogging");
    return (fmi3Status)fmu_set_debug_logging(INST(instance), loggingOn, nCategories, categories);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath;
    (void)visible;
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    Fmi3Env *env = (Fmi3Env *)calloc(1, sizeof(Fmi3Env));
    if (env == NULL) return NULL;
    env->env = instanceEnvironment;
    env->log = logMessage;
    const char *name = instanceName ? instanceName : "?";
    if (nRequiredIntermediateVariables > 0) {
        log_trampoline(env, name, FMU_ERROR, "logStatusError",
                       "fmi3InstantiateCoSimulation: intermediate variables are not provided by " MODEL_IDENTIFIER);
        free(env);
        return NULL;
    }
    Instance *in = fmu_instantiate(instanceName, instantiationToken, log_trampoline, env, NULL, NULL, NULL, loggingOn);
    if (in == NULL) {
        free(env);
        return NULL;
    }
    in->event_mode_used = eventModeUsed ? 1 : 0;
    in->early_return_allowed = earlyReturnAllowed ? 1 : 0;
    return in;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (instance == NULL) return;
    void *env = INST(instance)->log_env;
    fmu_free(INST(instance));
    free(env);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    GUARD(instance, "fmi3EnterInitializationMode");
    FmuStatus st = fmu_setup(INST(instance), startTime, stopTimeDefined, stopTime);
    if (st >= FMU_ERROR) return (fmi3Status)st;
    return (fmi3Status)fmu_enter_init(INST(instance));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    GUARD(instance, "fmi3ExitInitializationMode");
    return (fmi3Status)fmu_exit_init(INST(instance));
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    GUARD(instance, "fmi3Terminate");
    return (fmi3Status)fmu_terminate(INST(instance));
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    GUARD(instance, "fmi3Reset");
    return (fmi3Status)fmu_reset(INST(instance));
}

/* --- get / set --- */

#define MAX_BATCH 64

static int check_counts(Instance *in, const char *fn, size_t nvr, size_t nvalues) {
    if (nvr != nvalues) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "%s: nValues = %zu differs from nValueReferences = %zu (all variables are scalars)", fn, nvalues, nvr);
        return 0;
    }
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    if (instance == NULL) return fmi3Error;
    if (fmu_log_on(INST(instance), LOG_CALLS))
        return get_float64_logged(instance, valueReferences, nValueReferences, values, nValues);
    if (!check_counts(INST(instance), "fmi3GetFloat64", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)fmu_get(INST(instance), "fmi3GetFloat64", VT_REAL, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    if (instance == NULL) return fmi3Error;
    if (fmu_log_on(INST(instance), LOG_CALLS))
        return set_float64_logged(instance, valueReferences, nValueReferences, values, nValues);
    if (!check_counts(INST(instance), "fmi3SetFloat64", nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)fmu_set(INST(instance), "fmi3SetFloat64", VT_REAL, valueReferences, nValueReferences, values);
}

static fmi3Status get_small(Instance *in, const char *fn, VarType t, const fmi3ValueReference vr[], size_t nvr,
                            size_t nvalues, double buf[MAX_BATCH]) {
    if (!check_counts(in, fn, nvr, nvalues)) return fmi3Error;
    if (nvr > MAX_BATCH) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: at most %d values per call", fn, MAX_BATCH);
        return fmi3Error;
    }
    return (fmi3Status)fmu_get(in, fn, t, vr, nvr, buf);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues) {
    GUARD(instance, "fmi3GetInt32");
    double buf[MAX_BATCH];
    if (nValueReferences > 0 && values == NULL)
        return (fmi3Status)fmu_get(INST(instance), "fmi3GetInt32", VT_INTEGER, valueReferences, nValueReferences, NULL);
    fmi3Status st = get_small(INST(instance), "fmi3GetInt32", VT_INTEGER, valueReferences, nValueReferences, nValues, buf);
    if (st > fmi3Warning) return st;
    for (size_t i = 0; i < nValueReferences; ++i) values[i] = (fmi3Int32)buf[i];
    return st;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues) {
    GUARD(instance, "fmi3GetBoolean");
    double buf[MAX_BATCH];
    if (nValueReferences > 0 && values == NULL)
        return (fmi3Status)fmu_get(INST(instance), "fmi3GetBoolean", VT_BOOLEAN, valueReferences, nValueReferences,
                                   NULL);
    fmi3Status st =
        get_small(INST(instance), "fmi3GetBoolean", VT_BOOLEAN, valueReferences, nValueReferences, nValues, buf);
    if (st > fmi3Warning) return st;
    for (size_t i = 0; i < nValueReferences; ++i) values[i] = buf[i] != 0.0;
    return st;
}

static fmi3Status set_small(Instance *in, const char *fn, VarType t, const fmi3ValueReference vr[], size_t nvr,
                            size_t nvalues, const double buf[]) {
    if (!check_counts(in, fn, nvr, nvalues)) return fmi3Error;
    return (fmi3Status)fmu_set(in, fn, t, vr, nvr, buf);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues) {
    GUARD(instance, "fmi3SetInt32");
    if (nValueReferences > MAX_BATCH || (nValueReferences > 0 && values == NULL))
        return set_small(INST(instance), "fmi3SetInt32", VT_INTEGER, valueReferences, nValueReferences, nValues,
                         NULL);
    double buf[MAX_BATCH];
    for (size_t i = 0; i < nValueReferences; ++i) buf[i] = (double)values[i];
    return set_small(INST(instance), "fmi3SetInt32", VT_INTEGER, valueReferences, nValueReferences, nValues, buf);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues) {
    GUARD(instance, "fmi3SetBoolean");
    if (nValueReferences > MAX_BATCH || (nValueReferences > 0 && values == NULL))
        return set_small(INST(instance), "fmi3SetBoolean", VT_BOOLEAN, valueReferences, nValueReferences, nValues,
                         NULL);
    double buf[MAX_BATCH];
    for (size_t i = 0; i < nValueReferences; ++i) buf[i] = values[i] ? 1.0 : 0.0;
    return set_small(INST(instance), "fmi3SetBoolean", VT_BOOLEAN, valueReferences, nValueReferences, nValues, buf);
}

/* --- dependencies (from the generated table: outputs depend on nothing unless declared in model.toml) --- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies (dependencies are in modelDescription.xml)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies (dependencies are in modelDescription.xml)");
}

/* --- FMU state --- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GUARD(instance, "fmi3GetFMUState");
    return (fmi3Status)fmu_get_state(INST(instance), FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    GUARD(instance, "fmi3SetFMUState");
    return (fmi3Status)fmu_set_state(INST(instance), FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    GUARD(instance, "fmi3FreeFMUState");
    return (fmi3Status)fmu_free_state(INST(instance), FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    GUARD(instance, "fmi3SerializedFMUStateSize");
    if (FMUState == NULL || size == NULL) {
        fmu_log(INST(instance), FMU_ERROR, LOG_STATUS_ERROR, "fmi3SerializedFMUStateSize: FMUState or size is NULL");
        return fmi3Error;
    }
    *size = fmu_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    GUARD(instance, "fmi3SerializeFMUState");
    return (fmi3Status)fmu_serialize(INST(instance), FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    GUARD(instance, "fmi3DeserializeFMUState");
    return (fmi3Status)fmu_deserialize(INST(instance), serializedState, size, FMUState);
}

/* --- co-simulation --- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(instance, "fmi3DoStep");
    if (eventHandlingNeeded == NULL || terminateSimulation == NULL || earlyReturn == NULL ||
        lastSuccessfulTime == NULL) {
        fmu_log(INST(instance), FMU_ERROR, LOG_STATUS_ERROR,
                "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not "
                "be NULL");
        return fmi3Error;
    }
    double h = communicationStepSize;
    int early = 0, event = 0;
    fmu_event_step(INST(instance), currentCommunicationPoint, communicationStepSize, &h, &early, &event);
    FmuStatus st = fmu_do_step(INST(instance), currentCommunicationPoint, h);
    *eventHandlingNeeded = (st < FMU_ERROR && event) ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = (st < FMU_ERROR && early) ? fmi3True : fmi3False;
    *lastSuccessfulTime = INST(instance)->time;
    if (*earlyReturn)
        fmu_log(INST(instance), FMU_OK, LOG_EVENTS, "fmi3DoStep: early return at the time event t = %.17g s",
                INST(instance)->time);
    return (fmi3Status)st;
}

/* --- event mode --- */

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    GUARD(instance, "fmi3EnterEventMode");
    return (fmi3Status)fmu_enter_event_mode(INST(instance));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    GUARD(instance, "fmi3UpdateDiscreteStates");
    if (!fmu_allowed(INST(instance), "fmi3UpdateDiscreteStates", ST(LS_EVENT_MODE))) return fmi3Error;
    if (discreteStatesNeedUpdate == NULL || terminateSimulation == NULL || nominalsOfContinuousStatesChanged == NULL ||
        valuesOfContinuousStatesChanged == NULL || nextEventTimeDefined == NULL || nextEventTime == NULL) {
        fmu_log(INST(instance), FMU_ERROR, LOG_STATUS_ERROR,
                "fmi3UpdateDiscreteStates: none of the six output arguments may be NULL");
        return fmi3Error;
    }
    int defined = 0;
    double te = 0.0;
    FmuStatus st = fmu_update_discrete_states(INST(instance), &defined, &te);
    /* one update settles every discrete state: the models act once per event instant */
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = (st < FMU_ERROR && defined) ? fmi3True : fmi3False;
    *nextEventTime = te;
    return (fmi3Status)st;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    GUARD(instance, "fmi3EnterStepMode");
    return (fmi3Status)fmu_enter_step_mode(INST(instance));
}

/* --- not supported by a co-simulation FMU without clocks, model exchange, arrays of other types ---
 * Each returns fmi3Error and logs why; their parameters are unused by design. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage) {
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateModelExchange: " MODEL_IDENTIFIER " supports co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateScheduledExecution: " MODEL_IDENTIFIER " supports co-simulation only");
    return NULL;
}

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float32 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetFloat32");
}

fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int8 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetInt8");
}

fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt8 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetUInt8");
}

fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int16 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetInt16");
}

fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt16 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetUInt16");
}

fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt32 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetUInt32");
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Int64 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetInt64");
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetUInt64");
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3String values[], size_t nValues) {
    return unsupported(instance, "fmi3GetString");
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    return unsupported(instance, "fmi3GetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[]) {
    return unsupported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float32 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetFloat32");
}

fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int8 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetInt8");
}

fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt8 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetUInt8");
}

fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int16 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetInt16");
}

fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt16 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetUInt16");
}

fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt32 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetUInt32");
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int64 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetInt64");
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 values[], size_t nValues) {
    return unsupported(instance, "fmi3SetUInt64");
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3String values[], size_t nValues) {
    return unsupported(instance, "fmi3SetString");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    return unsupported(instance, "fmi3SetBinary");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Clock values[]) {
    return unsupported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    return unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    return unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    return unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Float64 shifts[]) {
    return unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 intervals[]) {
    return unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Float64 shifts[]) {
    return unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* enterEventMode, fmi3Boolean* terminateSimulation) {
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    return unsupported(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates) {
    return unsupported(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates) {
    return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    return unsupported(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    return unsupported(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators) {
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates) {
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime) {
    return unsupported(instance, "fmi3ActivateModelPartition");
}
