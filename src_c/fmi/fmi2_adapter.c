/* FMI 2.0 co-simulation adapter: maps the FMI 2.0 API onto the instance model (fmu_instance.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_instance.h"

typedef struct {
    fmi2CallbackFunctions cb;
} Fmi2Env;

static void log_trampoline(void *env, const char *name, FmuStatus st, const char *cat, const char *msg) {
    const fmi2CallbackFunctions *cb = (const fmi2CallbackFunctions *)env;
    if (cb == NULL || cb->logger == NULL) return;
    /* the FMI 2 logger takes a printf format: escape '%' */
    char esc[2048];
    size_t j = 0;
    for (size_t i = 0; msg[i] != '\0' && j + 2 < sizeof esc; ++i) {
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    cb->logger(cb->componentEnvironment, name, (fmi2Status)st, cat, esc);
}

#define INST(c) ((Instance *)(c))
#define GUARD(c, fn)                                                                                                 \
    do {                                                                                                             \
        if ((c) == NULL) return fmi2Error;                                                                           \
        if (fmu_log_on(INST(c), LOG_CALLS)) fmu_log_call(INST(c), fn);                                                \
    } while (0)

/* The calls of a master's inner loop (GetReal, SetReal, DoStep): the NULL check, then a tail call. Logging the
 * call (logCalls on) goes through a cold function that logs and makes the same call, so the common path saves
 * no register (GUARD's call of fmu_log_call would keep the arguments across it). */
static FMU_COLD fmi2Status get_real_logged(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                           fmi2Real value[]) {
    fmu_log_call(INST(c), "fmi2GetReal");
    return (fmi2Status)fmu_get(INST(c), "fmi2GetReal", VT_REAL, vr, nvr, value);
}

static FMU_COLD fmi2Status set_real_logged(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                           const fmi2Real value[]) {
    fmu_log_call(INST(c), "fmi2SetReal");
    return (fmi2Status)fmu_set(INST(c), "fmi2SetReal", VT_REAL, vr, nvr, value);
}

static FMU_COLD fmi2Status do_step_logged(fmi2Component c, fmi2Real t, fmi2Real h) {
    fmu_log_call(INST(c), "fmi2DoStep");
    return (fmi2Status)fmu_do_step(INST(c), t, h);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    GUARD(c, "fmi2SetDebugLogging");
    return (fmi2Status)fmu_set_debug_logging(INST(c), loggingOn, nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL) return NULL;
    Fmi2Env *env = (Fmi2Env *)calloc(1, sizeof(Fmi2Env));
    if (env == NULL) return NULL;
    env->cb = *functions;
    if (fmuType != fmi2CoSimulation) {
        log_trampoline(&env->cb, instanceName ? instanceName : "?", FMU_ERROR, "logStatusError",
                       "fmi2Instantiate: " MODEL_IDENTIFIER " supports fmi2CoSimulation only");
        free(env);
        return NULL;
    }
    Instance *in = fmu_instantiate(instanceName, fmuGUID, log_trampoline, &env->cb, NULL, NULL, NULL, loggingOn);
    if (in == NULL) {
        free(env);
        return NULL;
    }
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c == NULL) return;
    void *env = INST(c)->log_env;
    fmu_free(INST(c));
    free(env);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    GUARD(c, "fmi2SetupExperiment");
    return (fmi2Status)fmu_setup(INST(c), startTime, stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    GUARD(c, "fmi2EnterInitializationMode");
    return (fmi2Status)fmu_enter_init(INST(c));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    GUARD(c, "fmi2ExitInitializationMode");
    return (fmi2Status)fmu_exit_init(INST(c));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    GUARD(c, "fmi2Terminate");
    return (fmi2Status)fmu_terminate(INST(c));
}

fmi2Status fmi2Reset(fmi2Component c) {
    GUARD(c, "fmi2Reset");
    return (fmi2Status)fmu_reset(INST(c));
}

/* --- get / set: values travel as double inside the instance model --- */

#define MAX_BATCH 64

static fmi2Status get_as(Instance *in, const char *fn, VarType t, const fmi2ValueReference vr[], size_t n,
                         double *buf) {
    return (fmi2Status)fmu_get(in, fn, t, vr, n, buf);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    if (c == NULL) return fmi2Error;
    if (fmu_log_on(INST(c), LOG_CALLS)) return get_real_logged(c, vr, nvr, value);
    return (fmi2Status)fmu_get(INST(c), "fmi2GetReal", VT_REAL, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    GUARD(c, "fmi2GetInteger");
    if (nvr > 0 && value == NULL) return get_as(INST(c), "fmi2GetInteger", VT_INTEGER, vr, nvr, NULL);
    for (size_t i = 0; i < nvr; i += MAX_BATCH) {
        size_t m = nvr - i < MAX_BATCH ? nvr - i : MAX_BATCH;
        double buf[MAX_BATCH];
        fmi2Status st = get_as(INST(c), "fmi2GetInteger", VT_INTEGER, vr ? vr + i : NULL, m, buf);
        if (st > fmi2Warning) return st;
        for (size_t j = 0; j < m; ++j) value[i + j] = (fmi2Integer)buf[j];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    GUARD(c, "fmi2GetBoolean");
    if (nvr > 0 && value == NULL) return get_as(INST(c), "fmi2GetBoolean", VT_BOOLEAN, vr, nvr, NULL);
    for (size_t i = 0; i < nvr; i += MAX_BATCH) {
        size_t m = nvr - i < MAX_BATCH ? nvr - i : MAX_BATCH;
        double buf[MAX_BATCH];
        fmi2Status st = get_as(INST(c), "fmi2GetBoolean", VT_BOOLEAN, vr ? vr + i : NULL, m, buf);
        if (st > fmi2Warning) return st;
        for (size_t j = 0; j < m; ++j) value[i + j] = buf[j] != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    GUARD(c, "fmi2GetString");
    if (nvr == 0) return fmi2OK;
    fmu_log(INST(c), FMU_ERROR, LOG_STATUS_ERROR, "fmi2GetString: %s has no String variables", MODEL_IDENTIFIER);
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    if (c == NULL) return fmi2Error;
    if (fmu_log_on(INST(c), LOG_CALLS)) return set_real_logged(c, vr, nvr, value);
    return (fmi2Status)fmu_set(INST(c), "fmi2SetReal", VT_REAL, vr, nvr, value);
}

static fmi2Status set_ints(Instance *in, const char *fn, VarType t, const fmi2ValueReference vr[], size_t nvr,
                           const int value[]) {
    if (nvr > 0 && value == NULL) return (fmi2Status)fmu_set(in, fn, t, vr, nvr, NULL);
    if (nvr > MAX_BATCH) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: at most %d values per call", fn, MAX_BATCH);
        return fmi2Error;
    }
    double buf[MAX_BATCH];
    for (size_t j = 0; j < nvr; ++j) buf[j] = t == VT_BOOLEAN ? (value[j] ? 1.0 : 0.0) : (double)value[j];
    return (fmi2Status)fmu_set(in, fn, t, vr, nvr, buf);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    GUARD(c, "fmi2SetInteger");
    return set_ints(INST(c), "fmi2SetInteger", VT_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    GUARD(c, "fmi2SetBoolean");
    return set_ints(INST(c), "fmi2SetBoolean", VT_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    GUARD(c, "fmi2SetString");
    if (nvr == 0) return fmi2OK;
    fmu_log(INST(c), FMU_ERROR, LOG_STATUS_ERROR, "fmi2SetString: %s has no String variables", MODEL_IDENTIFIER);
    return fmi2Error;
}

/* --- FMU state --- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD(c, "fmi2GetFMUstate");
    return (fmi2Status)fmu_get_state(INST(c), FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    GUARD(c, "fmi2SetFMUstate");
    return (fmi2Status)fmu_set_state(INST(c), FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD(c, "fmi2FreeFMUstate");
    return (fmi2Status)fmu_free_state(INST(c), FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    GUARD(c, "fmi2SerializedFMUstateSize");
    if (FMUstate == NULL || size == NULL) {
        fmu_log(INST(c), FMU_ERROR, LOG_STATUS_ERROR, "fmi2SerializedFMUstateSize: FMUstate or size is NULL");
        return fmi2Error;
    }
    *size = fmu_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    GUARD(c, "fmi2SerializeFMUstate");
    return (fmi2Status)fmu_serialize(INST(c), FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    GUARD(c, "fmi2DeSerializeFMUstate");
    return (fmi2Status)fmu_deserialize(INST(c), (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    GUARD(c, "fmi2GetDirectionalDerivative");
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetDirectionalDerivative");
}

/* --- co-simulation --- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    GUARD(c, "fmi2SetRealInputDerivatives");
    if (nvr > 0 && (vr == NULL || order == NULL || value == NULL)) {
        fmu_log(INST(c), FMU_ERROR, LOG_STATUS_ERROR, "fmi2SetRealInputDerivatives: NULL array with nvr = %zu", nvr);
        return fmi2Error;
    }
    for (size_t i = 0; i < nvr; ++i) {
        FmuStatus st = fmu_set_input_rate(INST(c), vr[i], order[i], value[i]);
        if (st >= FMU_ERROR) return (fmi2Status)st;
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    GUARD(c, "fmi2GetRealOutputDerivatives");
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL) return fmi2Error;
    if (fmu_log_on(INST(c), LOG_CALLS)) return do_step_logged(c, currentCommunicationPoint, communicationStepSize);
    return (fmi2Status)fmu_do_step(INST(c), currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    GUARD(c, "fmi2CancelStep");
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2CancelStep (doStep never returns fmi2Pending)");
}

static fmi2Status null_value(Instance *in, const char *fn) {
    fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: value is NULL", fn);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    GUARD(c, "fmi2GetStatus");
    if (value == NULL) return null_value(INST(c), "fmi2GetStatus");
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;
        return fmi2OK;
    }
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetStatus for this status kind");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    GUARD(c, "fmi2GetRealStatus");
    if (value == NULL) return null_value(INST(c), "fmi2GetRealStatus");
    if (s == fmi2LastSuccessfulTime) {
        *value = INST(c)->time;
        return fmi2OK;
    }
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetRealStatus for this status kind");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    GUARD(c, "fmi2GetIntegerStatus");
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    GUARD(c, "fmi2GetBooleanStatus");
    if (value == NULL) return null_value(INST(c), "fmi2GetBooleanStatus");
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetBooleanStatus for this status kind");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    GUARD(c, "fmi2GetStringStatus");
    return (fmi2Status)fmu_unsupported(INST(c), "fmi2GetStringStatus");
}
