/* The instance model shared by the FMI 2.0 and 3.0 adapters (see fmu_instance.h). */
#include "fmu_instance.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_model.h"

/* The states in which get and set may be called at all (which variable may be set is VarFast.set_key). */
#define GET_STATES \
    (ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) | ST(LS_STEP_MODE) | ST(LS_TERMINATED) | ST(LS_ERROR))
#define SET_CALL_STATES (ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) | ST(LS_STEP_MODE))

#define SNAPSHOT_MAGIC 0x46524d55u /* "FRMU" */

static const char *const CATEGORY_NAMES[N_LOG_CATEGORIES] = {"logEvents", "logStatusWarning", "logStatusError",
                                                             "logCalls"};
static const char *const STATE_NAMES[] = {"Instantiated", "InitializationMode", "EventMode", "StepMode",
                                          "Terminated",   "Error",              "Fatal"};

static uint64_t token_hash(const char *s) {
    uint64_t h = 1469598103934665603ull; /* FNV-1a */
    while (*s) {
        h ^= (unsigned char)*s++;
        h *= 1099511628211ull;
    }
    return h;
}

static uint64_t fnv_bytes(uint64_t h, const unsigned char *p, size_t n) {
    for (size_t i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}

/* FNV-1a over every byte of a snapshot except its checksum field. */
static uint64_t snapshot_checksum(const FmuSnapshot *s) {
    const unsigned char *b = (const unsigned char *)s;
    size_t at = offsetof(FmuSnapshot, checksum), after = at + sizeof s->checksum;
    return fnv_bytes(fnv_bytes(1469598103934665603ull, b, at), b + after, sizeof *s - after);
}

static void set_starts(Instance *in) {
    for (int i = 0; i < N_VARS; ++i) in->v[i] = VAR_TABLE[i].start;
    memset(&in->s, 0, sizeof in->s);
    in->time = in->t_base = in->t_start = 0.0;
    in->n_steps = 0;
    in->h_last = 0.0;
    in->has_stop = 0;
    in->t_stop = 0.0;
    in->dirty = 1;
}

Instance *fmu_instantiate(const char *name, const char *token, FmuLogFn log, void *log_env, FmuAllocFn alloc,
                          FmuFreeFn dealloc, void *mem_env, int logging_on) {
    if (name == NULL || name[0] == '\0') {
        if (log) log(log_env, "?", FMU_ERROR, "logStatusError", "instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (token == NULL || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        if (log) {
            char msg[256];
            snprintf(msg, sizeof msg, "instantiate: token %s does not match this FMU (%s expects %s)",
                     token ? token : "(null)", MODEL_IDENTIFIER, INSTANTIATION_TOKEN);
            log(log_env, name, FMU_ERROR, "logStatusError", msg);
        }
        return NULL;
    }
    Instance *in = (Instance *)calloc(1, sizeof(Instance));
    if (in == NULL) return NULL;
    size_t len = strlen(name);
    in->name = (char *)malloc(len + 1);
    if (in->name == NULL) {
        free(in);
        return NULL;
    }
    memcpy(in->name, name, len + 1);
    in->log = log;
    in->log_env = log_env;
    in->alloc = alloc;
    in->dealloc = dealloc;
    in->mem_env = mem_env;
    in->logging_on = logging_on ? 1 : 0;
    for (int c = 0; c < N_LOG_CATEGORIES; ++c) in->category_on[c] = 1;
    in->state = LS_INSTANTIATED;
    set_starts(in);
    return in;
}

/* An FMU state as allocated: the snapshot the importer's FMUstate points to, in a list of its instance's live
 * states, so that freeing the instance frees those the importer did not (FMI: freeInstance releases all memory
 * the FMU allocated). */
typedef struct StateNode {
    struct StateNode *prev, *next;
    Instance *owner;
    FmuSnapshot snap;
} StateNode;

static StateNode *node_of(void *state) { return (StateNode *)(void *)((char *)state - offsetof(StateNode, snap)); }

static FmuSnapshot *state_new(Instance *in) {
    StateNode *n =
        (StateNode *)(in->alloc ? in->alloc(in->mem_env, sizeof(StateNode)) : calloc(1, sizeof(StateNode)));
    if (n == NULL) return NULL;
    n->owner = in;
    n->prev = NULL;
    n->next = (StateNode *)in->states;
    if (n->next) n->next->prev = n;
    in->states = n;
    return &n->snap;
}

static void state_release(StateNode *n) {
    Instance *o = n->owner;
    if (n->prev)
        n->prev->next = n->next;
    else
        o->states = n->next;
    if (n->next) n->next->prev = n->prev;
    if (o->dealloc)
        o->dealloc(o->mem_env, n);
    else
        free(n);
}

void fmu_free(Instance *in) {
    if (in == NULL) return;
    while (in->states) state_release((StateNode *)in->states);
    free(in->name);
    free(in);
}

void fmu_log(const Instance *in, FmuStatus status, LogCategory cat, const char *fmt, ...) {
    if (in == NULL || in->log == NULL) return;
    /* errors and warnings always reach the importer; other categories only with debug logging on */
    int always = (status >= FMU_WARNING);
    if (!always && !(in->logging_on && in->category_on[cat])) return;
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    in->log(in->log_env, in->name, status, CATEGORY_NAMES[cat], msg);
}

void fmu_log_call(const Instance *in, const char *fn) { fmu_log(in, FMU_OK, LOG_CALLS, "%s", fn); }

FmuStatus fmu_set_debug_logging(Instance *in, int on, size_t n, const char *const categories[]) {
    if (n > 0 && categories == NULL) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "setDebugLogging: categories is NULL but nCategories = %zu", n);
        return FMU_ERROR;
    }
    in->logging_on = on ? 1 : 0;
    if (n == 0) {
        for (int c = 0; c < N_LOG_CATEGORIES; ++c) in->category_on[c] = on ? 1 : 0;
        return FMU_OK;
    }
    for (size_t i = 0; i < n; ++i) {
        int found = 0;
        for (int c = 0; c < N_LOG_CATEGORIES; ++c) {
            if (categories[i] && strcmp(categories[i], CATEGORY_NAMES[c]) == 0) {
                in->category_on[c] = on ? 1 : 0;
                found = 1;
            }
        }
        if (!found) {
            fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                    "setDebugLogging: unknown log category '%s' (allowed: logEvents, logStatusWarning, "
                    "logStatusError, logCalls)",
                    categories[i] ? categories[i] : "(null)");
            return FMU_ERROR;
        }
    }
    return FMU_OK;
}

int fmu_refused(Instance *in, const char *fn) {
    fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: not allowed in state %s", fn, STATE_NAMES[in->state]);
    return 0;
}

FmuStatus fmu_setup(Instance *in, double t_start, int has_stop, double t_stop) {
    if (!fmu_allowed(in, "setupExperiment", ST(LS_INSTANTIATED))) return FMU_ERROR;
    if (!isfinite(t_start) || (has_stop && (!isfinite(t_stop) || t_stop < t_start))) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "setupExperiment: startTime = %g, stopTime = %g: startTime must be finite and stopTime finite "
                "and >= startTime",
                t_start, t_stop);
        return FMU_ERROR;
    }
    in->t_start = in->time = in->t_base = t_start;
    in->has_stop = has_stop;
    in->t_stop = t_stop;
    return FMU_OK;
}

FmuStatus fmu_enter_init(Instance *in) {
    if (!fmu_allowed(in, "enterInitializationMode", ST(LS_INSTANTIATED))) return FMU_ERROR;
    in->state = LS_INITIALIZATION_MODE;
    return FMU_OK;
}

/* The outputs before a model call (the glue writes only outputs into in->v, see fmu_model.h), so that a failed
 * call can put back the values of the last good communication point. */
typedef struct {
    double v[N_OUTPUTS > 0 ? N_OUTPUTS : 1];
} SavedOutputs;

static void outputs_save(const Instance *in, SavedOutputs *saved) {
    for (int k = 0; k < N_OUTPUTS; ++k) saved->v[k] = in->v[OUTPUT_IX[k]];
}

/* Whether every output is finite, in one pass without a branch per output: x * 0 is (+-)0 for a finite x and
 * NaN for an infinite or NaN one, and a NaN makes a sum NaN. With the outputs one block of in->v (the generated
 * OUTPUTS_CONTIGUOUS), two at a time in a pair of doubles (GCC/Clang vector extension: one SSE2 or NEON
 * instruction per pair, plain code elsewhere); else four sums (outputs k mod 4), added at the end. */
#if defined(__GNUC__) && OUTPUTS_CONTIGUOUS
typedef double OutputPair __attribute__((vector_size(2 * sizeof(double))));
static int outputs_finite(const Instance *in) {
    const double *o = &in->v[OUTPUT_IX[0]];
    OutputPair z = {0.0, 0.0};
    for (int k = 0; k + 2 <= N_OUTPUTS; k += 2) {
        OutputPair x;
        memcpy(&x, o + k, sizeof x); /* unaligned load */
        z += x * 0.0;
    }
    double sum = z[0] + z[1];
    if (N_OUTPUTS & 1) sum += o[N_OUTPUTS - 1] * 0.0;
    return sum == 0.0;
}
#else
static int outputs_finite(const Instance *in) {
    double z[4] = {0.0, 0.0, 0.0, 0.0};
    for (int k = 0; k < N_OUTPUTS; ++k) z[k & 3] += in->v[OUTPUT_IX[k]] * 0.0;
    return (z[0] + z[1]) + (z[2] + z[3]) == 0.0;
}
#endif

/* outputs_checked's failure path: name every non-finite output, restore, enter Error. */
static FMU_NOINLINE FmuStatus outputs_failed(Instance *in, FmuStatus st, const SavedOutputs *saved, const char *fn) {
    for (int k = 0; st < FMU_ERROR && k < N_OUTPUTS; ++k) {
        const int i = OUTPUT_IX[k];
        if (!isfinite(in->v[i])) {
            fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s at t = %g: output %s became non-finite (%g)", fn, in->time,
                    VAR_TABLE[i].name, in->v[i]);
            st = FMU_ERROR;
        }
    }
    if (st >= FMU_ERROR) {
        for (int k = 0; k < N_OUTPUTS; ++k) in->v[OUTPUT_IX[k]] = saved->v[k];
        in->state = LS_ERROR;
    }
    return st;
}

/* After a model call that may change outputs: if it failed or left an output non-finite, say why, put back
 * the values of the last good communication point (`saved`; so that nothing non-finite is ever returned) and
 * enter Error. */
static inline FmuStatus outputs_checked(Instance *in, FmuStatus st, const SavedOutputs *saved, const char *fn) {
    if (st < FMU_ERROR && outputs_finite(in)) return st;
    return outputs_failed(in, st, saved, fn);
}

/* Initial state and every output at the start time from the parameters and inputs set so far: what
 * exitInitializationMode establishes, computed on demand (FMI: calculated outputs are available in
 * Initialization Mode). The model starts from a zeroed state each time, so the result depends only on the
 * variables; it is kept, and exitInitializationMode recomputes only if something was set since. */
static FmuStatus initial_outputs(Instance *in, const char *fn) {
    SavedOutputs saved;
    outputs_save(in, &saved);
    memset(&in->s, 0, sizeof in->s);
    FmuStatus st = outputs_checked(in, model_exit_init(in), &saved, fn);
    if (st < FMU_ERROR) in->dirty = 0;
    return st;
}

FmuStatus fmu_exit_init(Instance *in) {
    if (!fmu_allowed(in, "exitInitializationMode", ST(LS_INITIALIZATION_MODE))) return FMU_ERROR;
    FmuStatus st = in->dirty ? initial_outputs(in, "exitInitializationMode") : FMU_OK;
    if (st >= FMU_ERROR) return st;
    in->state = in->event_mode_used ? LS_EVENT_MODE : LS_STEP_MODE; /* FMI 3.0: Event Mode first if used */
    return st;
}

/* Whether a doStep from t of size h may be taken now: in Step Mode, both finite, h > 0, a finite end, and t the
 * FMU's time (steps are contiguous, to a tolerance); if not, say why. */
static FMU_NOINLINE int step_call_ok(Instance *in, double t, double h) {
    if (!fmu_allowed(in, "doStep", ST(LS_STEP_MODE))) return 0;
    if (!isfinite(t) || !isfinite(h) || !(h > 0.0)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "doStep: currentCommunicationPoint = %g, communicationStepSize = %g: both must be finite and the "
                "step size > 0",
                t, h);
        return 0;
    }
    if (!isfinite(in->time + h)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "doStep: communicationStepSize = %g from t = %g: the end of the step is not a finite time", h,
                in->time);
        return 0;
    }
    double tol = 1e-9 * (fabs(in->time) > 1.0 ? fabs(in->time) : 1.0);
    if (fabs(t - in->time) > tol) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "doStep: currentCommunicationPoint = %.17g does not match the FMU's time %.17g (steps must be "
                "contiguous)",
                t, in->time);
        return 0;
    }
    return 1;
}

/* The end of a step taken: the FMU's time advanced by h, kept exact (start + n h while the step size is
 * constant); the outputs are current. */
static inline void advance_time(Instance *in, double h) {
    if (h == in->h_last) {
        in->n_steps += 1;
    } else {
        in->t_base = in->time;
        in->n_steps = 1;
        in->h_last = h;
    }
    in->time = in->t_base + (double)(int64_t)in->n_steps * in->h_last; /* (signed: one conversion instruction) */
    in->dirty = 0;
}

FmuStatus fmu_do_step(Instance *in, double t, double h) {
    /* the common call, in Step Mode from exactly the FMU's time with h > 0 and a finite end (so t and h are
     * finite too), passes every test of step_call_ok without it */
    const int common = in->state == LS_STEP_MODE && t == in->time && h > 0.0 && isfinite(t + h);
    if (!common && !step_call_ok(in, t, h)) return FMU_ERROR;
    if (!in->dirty && model_step_quiet(in, h)) { /* nothing but the time changes: outputs as they were */
        advance_time(in, h);
        return FMU_OK;
    }
    SavedOutputs saved;
    outputs_save(in, &saved);
    if (in->dirty) {
        FmuStatus st = outputs_checked(in, model_eval_outputs(in), &saved, "doStep");
        if (st >= FMU_ERROR) return st;
    }
    FmuStatus st = outputs_checked(in, model_do_step(in, in->time, h), &saved, "doStep");
    if (st >= FMU_ERROR) return st;
    advance_time(in, h);
    return st;
}

FmuStatus fmu_enter_event_mode(Instance *in) {
    if (!in->event_mode_used) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "enterEventMode: the instance was created with eventModeUsed = false (it has no Event Mode)");
        return FMU_ERROR;
    }
    if (!fmu_allowed(in, "enterEventMode", ST(LS_STEP_MODE))) return FMU_ERROR;
    in->state = LS_EVENT_MODE;
    return FMU_OK;
}

FmuStatus fmu_update_discrete_states(Instance *in, int *next_defined, double *next_time) {
    if (!fmu_allowed(in, "updateDiscreteStates", ST(LS_EVENT_MODE))) return FMU_ERROR;
    SavedOutputs saved;
    outputs_save(in, &saved);
    /* the actions due now (a sample, a switch), with the inputs set in this Event Mode */
    FmuStatus st = outputs_checked(in, model_eval_outputs(in), &saved, "updateDiscreteStates");
    if (st >= FMU_ERROR) return st;
    in->dirty = 0;
    const double te = model_next_event_time(in, in->time);
    *next_defined = isfinite(te) ? 1 : 0;
    *next_time = isfinite(te) ? te : in->time;
    if (fmu_log_on(in, LOG_EVENTS)) /* tested first: a variadic call costs its register spills even unlogged */
        fmu_log(in, FMU_OK, LOG_EVENTS, "updateDiscreteStates at t = %.17g s: next time event %s%.17g s", in->time,
                *next_defined ? "at " : "none, ", *next_time);
    return st;
}

FmuStatus fmu_enter_step_mode(Instance *in) {
    if (!fmu_allowed(in, "enterStepMode", ST(LS_EVENT_MODE))) return FMU_ERROR;
    in->state = LS_STEP_MODE;
    return FMU_OK;
}

void fmu_event_step(const Instance *in, double t, double h, double *h_taken, int *early, int *event_at_end) {
    *h_taken = h;
    *early = 0;
    *event_at_end = 0;
    if (!in->event_mode_used || in->state != LS_STEP_MODE || !(h > 0.0) || !isfinite(t + h)) return;
    const double te = model_next_event_time(in, in->time);
    if (!isfinite(te)) return;
    const double tol = 1e-9 * h; /* an event this close to the end of the step is on it */
    if (te < t + h - tol && in->early_return_allowed && te > t) {
        *h_taken = te - t;
        *early = 1;
        *event_at_end = 1;
    } else if (te <= t + h + tol) {
        *event_at_end = 1;
    }
}

FmuStatus fmu_terminate(Instance *in) {
    if (!fmu_allowed(in, "terminate",
                     ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) | ST(LS_STEP_MODE) | ST(LS_ERROR)))
        return FMU_ERROR;
    in->state = LS_TERMINATED;
    return FMU_OK;
}

FmuStatus fmu_reset(Instance *in) {
    if (!fmu_allowed(in, "reset", ST_ANY)) return FMU_ERROR;
    set_starts(in);
    in->state = LS_INSTANTIATED;
    return FMU_OK;
}

static const char *type_name(VarType t) {
    return t == VT_REAL ? "Real/Float64" : t == VT_INTEGER ? "Integer/Int32" : "Boolean";
}

static int lookup(Instance *in, const char *fn, unsigned vr, VarType type) {
    if (vr < 1 || vr > MAX_VR) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: unknown value reference %u (valid: 1..%d)", fn, vr, MAX_VR);
        return -1;
    }
    int ix = (int)vr - 1;
    if (VAR_TABLE[ix].type != type) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: variable %s (vr %u) is of type %s, not %s", fn,
                VAR_TABLE[ix].name, vr, type_name(VAR_TABLE[ix].type), type_name(type));
        return -1;
    }
    return ix;
}

/* The get with every check and message (any state, evaluation of stale outputs, time, bad references). */
static FMU_NOINLINE FmuStatus get_checked(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n,
                                          double out[]) {
    if (!fmu_allowed(in, fn, GET_STATES)) return FMU_ERROR;
    if (n > 0 && (vr == NULL || out == NULL)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: valueReferences or values is NULL with n = %zu", fn, n);
        return FMU_ERROR;
    }
    FmuStatus st = FMU_OK; /* outputs are evaluated when asked for (n > 0) after a set */
    if (n > 0 && in->dirty && (in->state == LS_STEP_MODE || in->state == LS_EVENT_MODE)) {
        SavedOutputs saved;
        outputs_save(in, &saved);
        st = outputs_checked(in, model_eval_outputs(in), &saved, fn);
        if (st >= FMU_ERROR) return st;
        in->dirty = 0;
    } else if (n > 0 && in->dirty && in->state == LS_INITIALIZATION_MODE) {
        st = initial_outputs(in, fn);
        if (st >= FMU_ERROR) return st;
    }
    for (size_t i = 0; i < n; ++i) {
        const unsigned ix = vr[i] - 1u; /* vr 0 wraps to UINT_MAX: the slow path below */
        if (ix < (unsigned)N_VARS && VAR_TABLE[ix].type == type) {
            out[i] = in->v[ix];
            continue;
        }
        if (vr[i] == 0 && type == VT_REAL) { /* the independent variable */
            out[i] = in->time;
            continue;
        }
        if (lookup(in, fn, vr[i], type) < 0) return FMU_ERROR;
    }
    return st;
}

/* A get in Step or Event Mode after a set that made the outputs stale: evaluate them, then get. */
static FMU_NOINLINE FmuStatus get_refreshed(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n,
                                            double out[]) {
    SavedOutputs saved;
    outputs_save(in, &saved);
    FmuStatus st = outputs_checked(in, model_eval_outputs(in), &saved, fn);
    if (st >= FMU_ERROR) return st;
    in->dirty = 0;
    for (size_t i = 0; i < n; ++i) { /* fmu_get's common path from here (the state and pointers are checked) */
        const unsigned ix = vr[i] - 1u;
        if (ix >= (unsigned)N_VARS || VAR_FAST[ix].type != type) return get_checked(in, fn, type, vr, n, out);
        out[i] = in->v[ix];
    }
    return FMU_OK; /* as fmu_get's common path (a warning of the evaluation was logged) */
}

/* The common path (outputs valid, every reference names a variable of the type): copies, nothing else; any
 * other case takes get_checked from the start (nothing has changed but out[]). */
FmuStatus fmu_get(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n, double out[]) {
    if (!(GET_STATES & ST(in->state)) || vr == NULL || out == NULL) return get_checked(in, fn, type, vr, n, out);
    if (in->dirty && (in->state == LS_STEP_MODE || in->state == LS_EVENT_MODE)) {
        /* the evaluation would change nothing (the outputs are those of the last good call, so finite): as
         * get_refreshed with it, without the call and its checks */
        if (!model_outputs_current(in)) return get_refreshed(in, fn, type, vr, n, out);
        in->dirty = 0;
    }
    if (in->dirty && in->state == LS_INITIALIZATION_MODE) /* the initial outputs, computed when asked for */
        return get_checked(in, fn, type, vr, n, out);
    if (n == 1) { /* the scalar get of a master's connection: the loop's one pass, without the loop */
        const unsigned ix = vr[0] - 1u;
        if (ix >= (unsigned)N_VARS || VAR_FAST[ix].type != type) return get_checked(in, fn, type, vr, n, out);
        out[0] = in->v[ix];
        return FMU_OK;
    }
    for (size_t i = 0; i < n; ++i) {
        const unsigned ix = vr[i] - 1u; /* vr 0 (time) wraps to UINT_MAX */
        if (ix >= (unsigned)N_VARS || VAR_FAST[ix].type != type) return get_checked(in, fn, type, vr, n, out);
        out[i] = in->v[ix];
    }
    return FMU_OK;
}

/* Whether variable `ix` may be set now (the generated VarFast.set_key); if not, say why. */
static int settable(Instance *in, const char *fn, int ix) {
    const VarInfo *vi = &VAR_TABLE[ix];
    const int ok = (VAR_FAST[ix].set_key & SET_KEY_OF(VAR_FAST[ix].type, ST(in->state))) != 0;
    if (!ok) {
        const char *why = vi->causality == CA_INPUT ? "an input may be set before termination only"
                          : vi->causality != CA_PARAMETER ? "only parameters and inputs can be set"
                          : vi->variability == VA_TUNABLE
                              ? "a tunable parameter may be set before termination only"
                              : "a fixed parameter may be set only before exitInitializationMode";
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: cannot set %s (vr %u) in state %s: %s", fn, vi->name, vi->vr,
                STATE_NAMES[in->state], why);
    }
    return ok;
}

/* Whether x is an allowed value of the variable: finite, integral for an Integer, within [min, max] (each end
 * open if exclusive; unbounded ends are -HUGE_VAL / HUGE_VAL). */
static int value_ok(const VarInfo *vi, double x) {
    int ok = isfinite(x);
    if (ok && vi->type == VT_INTEGER) ok = (x == floor(x));
    if (ok) ok = vi->min_exclusive ? x > vi->min : x >= vi->min;
    if (ok) ok = vi->max_exclusive ? x < vi->max : x <= vi->max;
    return ok;
}

static int in_range(Instance *in, const char *fn, int ix, double x) {
    const VarInfo *vi = &VAR_TABLE[ix];
    const int ok = value_ok(vi, x);
    if (!ok) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: %s = %g is out of range: allowed %s%g, %g%s [%s]", fn, vi->name,
                x, vi->min_exclusive ? "(" : "[", vi->min, vi->max, vi->max_exclusive ? ")" : "]", vi->unit);
    }
    return ok;
}

/* The one rule of when a set makes the outputs stale (set_checked, set_any and fmu_set decide with it): before
 * Step Mode any set does (Initialization Mode keeps them when no value changes, see set_checked); in Step Mode
 * only a set of a parameter or of an input some output depends on (the generated VarFast.stale_in_step). */
static inline int set_makes_stale(LifeState state, unsigned ix) {
    return (state != LS_STEP_MODE) | VAR_FAST[ix].stale_in_step;
}

/* Whether a set may store x in the variable of reference vr = ix + 1 now without further checks (the generated
 * VarFast facts): it exists, has the type and is settable in state `now` (an ST bit; one AND with its set key),
 * and x is an allowed value (in range; integral if the type is Integer). A refusal takes set_checked, which names
 * the reason. */
static inline int set_fast_ok(unsigned ix, VarType type, unsigned now, double x) {
    if (ix >= (unsigned)N_VARS) return 0;
    const VarFast *f = &VAR_FAST[ix];
    return (f->set_key & SET_KEY_OF(type, now)) && x >= f->lo && x <= f->hi &&
           !(type == VT_INTEGER && x != floor(x));
}

/* The set with every check and message. */
static FMU_NOINLINE FmuStatus set_checked(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n,
                                          const double val[]) {
    if (!fmu_allowed(in, fn, SET_CALL_STATES)) return FMU_ERROR;
    if (n > 0 && (vr == NULL || val == NULL)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: valueReferences or values is NULL with n = %zu", fn, n);
        return FMU_ERROR;
    }
    /* validate everything first so that a rejected call changes nothing */
    const unsigned now = ST(in->state);
    int dirties = 0;
    for (size_t i = 0; i < n; ++i) {
        const unsigned ix = vr[i] - 1u;
        if (set_fast_ok(ix, type, now, val[i])) {
            dirties |= set_makes_stale(in->state, ix);
            continue;
        }
        const int jx = lookup(in, fn, vr[i], type); /* the slow path names the reason */
        if (jx < 0 || !settable(in, fn, jx) || !in_range(in, fn, jx, val[i])) return FMU_ERROR;
        dirties |= set_makes_stale(in->state, (unsigned)jx);
    }
    int changed = 0;
    for (size_t i = 0; i < n; ++i) {
        changed |= memcmp(&in->v[vr[i] - 1], &val[i], sizeof val[i]) != 0;
        in->v[vr[i] - 1] = val[i];
    }
    /* the initial outputs are a function of the values only: in Initialization Mode, setting the values they
     * were computed from keeps them (no second design or warning when an importer sets again what it set) */
    if (dirties && (changed || in->state != LS_INITIALIZATION_MODE)) in->dirty = 1;
    return FMU_OK;
}

/* Initialization Mode: a set dirties only if it changes a value (see set_checked). */
static int init_unchanged(const Instance *in, const unsigned vr[], size_t n, const double val[]) {
    for (size_t i = 0; i < n; ++i)
        if (memcmp(&in->v[vr[i] - 1], &val[i], sizeof val[i]) != 0) return 0;
    return 1;
}

/* Any set but the common scalar one: every value valid for a variable settable now takes this path's own
 * validation loop; anything else takes set_checked, which names the problem (nothing has been written before
 * all are validated). */
static FMU_NOINLINE FmuStatus set_any(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n,
                                      const double val[]) {
    const unsigned now = ST(in->state);
    if (!(SET_CALL_STATES & now) || vr == NULL || val == NULL || n == 0) return set_checked(in, fn, type, vr, n, val);
    int dirties = 0;
    for (size_t i = 0; i < n; ++i) {
        const unsigned ix = vr[i] - 1u;
        if (!set_fast_ok(ix, type, now, val[i])) return set_checked(in, fn, type, vr, n, val);
        dirties |= set_makes_stale(in->state, ix);
    }
    if (in->state == LS_INITIALIZATION_MODE && init_unchanged(in, vr, n, val)) return FMU_OK;
    for (size_t i = 0; i < n; ++i) in->v[vr[i] - 1] = val[i];
    if (dirties) in->dirty = 1;
    return FMU_OK;
}

/* The common path, the scalar set of a master's connection outside Initialization Mode, in straight-line code
 * without a register to save: a value valid for a variable settable now is stored, and the outputs are
 * marked stale if the set makes them so. Anything else takes set_any, which decides the same way. */
FmuStatus fmu_set(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n, const double val[]) {
    const unsigned now = ST(in->state);
    if (n == 1 && vr != NULL && val != NULL && (now & (SET_CALL_STATES & ~ST(LS_INITIALIZATION_MODE)))) {
        const unsigned ix = vr[0] - 1u;
        if (set_fast_ok(ix, type, now, val[0])) {
            in->v[ix] = val[0];
            in->dirty |= set_makes_stale(in->state, ix);
            return FMU_OK;
        }
    }
    return set_any(in, fn, type, vr, n, val);
}

FmuStatus fmu_set_input_rate(Instance *in, unsigned vr, int order, double value) {
    const char *fn = "setRealInputDerivatives";
    int ix = lookup(in, fn, vr, VT_REAL);
    if (ix < 0) return FMU_ERROR;
    const int rate_ix = VAR_TABLE[ix].rate_input;
    if (rate_ix < 0 || order != 1) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "%s: input %s accepts no derivative of order %d (only order 1 on inputs with a rate input)", fn,
                VAR_TABLE[ix].name, order);
        return FMU_ERROR;
    }
    unsigned rvr = VAR_TABLE[rate_ix].vr;
    return fmu_set(in, fn, VT_REAL, &rvr, 1, &value);
}

/* --- FMU state --- */

static void snapshot_take(const Instance *in, FmuSnapshot *s) {
    memset(s, 0, sizeof *s);
    s->magic = SNAPSHOT_MAGIC;
    s->size = (uint32_t)sizeof *s;
    s->token_hash = token_hash(INSTANTIATION_TOKEN);
    s->state = in->state;
    s->time = in->time;
    s->t_base = in->t_base;
    s->h_last = in->h_last;
    s->n_steps = in->n_steps;
    s->dirty = in->dirty;
    memcpy(s->v, in->v, sizeof s->v);
    s->s = in->s;
    s->checksum = snapshot_checksum(s);
}

static int snapshot_valid(Instance *in, const FmuSnapshot *s, const char *fn) {
    if (s->magic != SNAPSHOT_MAGIC || s->size != sizeof *s || s->token_hash != token_hash(INSTANTIATION_TOKEN)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: the FMU state was not made by this FMU (%s)", fn,
                MODEL_IDENTIFIER);
        return 0;
    }
    if (s->checksum != snapshot_checksum(s)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: the FMU state is corrupted (checksum mismatch)", fn);
        return 0;
    }
    if (s->state > LS_TERMINATED) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s: the FMU state holds an invalid life-cycle state", fn);
        return 0;
    }
    return 1;
}

FmuStatus fmu_get_state(Instance *in, void **state) {
    if (!fmu_allowed(in, "getFMUState", ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) |
                                            ST(LS_STEP_MODE) | ST(LS_TERMINATED)))
        return FMU_ERROR;
    if (state == NULL) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "getFMUState: FMUState pointer is NULL");
        return FMU_ERROR;
    }
    FmuSnapshot *s = (FmuSnapshot *)*state;
    if (s == NULL) {
        s = state_new(in);
        if (s == NULL) {
            fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "getFMUState: out of memory");
            return FMU_ERROR;
        }
    } else if (!snapshot_valid(in, s, "getFMUState")) {
        return FMU_ERROR;
    }
    snapshot_take(in, s);
    *state = s;
    return FMU_OK;
}

FmuStatus fmu_set_state(Instance *in, const void *state) {
    if (!fmu_allowed(in, "setFMUState", ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) |
                                            ST(LS_STEP_MODE) | ST(LS_TERMINATED) | ST(LS_ERROR)))
        return FMU_ERROR;
    if (state == NULL) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "setFMUState: FMUState is NULL");
        return FMU_ERROR;
    }
    const FmuSnapshot *s = (const FmuSnapshot *)state;
    if (!snapshot_valid(in, s, "setFMUState")) return FMU_ERROR;
    in->state = s->state;
    in->time = s->time;
    in->t_base = s->t_base;
    in->h_last = s->h_last;
    in->n_steps = s->n_steps;
    in->dirty = s->dirty;
    memcpy(in->v, s->v, sizeof in->v);
    in->s = s->s;
    model_rebind(in);
    return FMU_OK;
}

FmuStatus fmu_free_state(Instance *in, void **state) {
    (void)in;
    if (state == NULL || *state == NULL) return FMU_OK;
    state_release(node_of(*state));
    *state = NULL;
    return FMU_OK;
}

size_t fmu_serialized_size(void) { return sizeof(FmuSnapshot); }

FmuStatus fmu_serialize(Instance *in, const void *state, unsigned char *buf, size_t size) {
    if (state == NULL || buf == NULL || size < sizeof(FmuSnapshot)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "serializeFMUState: NULL state or buffer, or buffer of %zu bytes is smaller than %zu", size,
                sizeof(FmuSnapshot));
        return FMU_ERROR;
    }
    if (!snapshot_valid(in, (const FmuSnapshot *)state, "serializeFMUState")) return FMU_ERROR;
    memcpy(buf, state, sizeof(FmuSnapshot));
    return FMU_OK;
}

FmuStatus fmu_deserialize(Instance *in, const unsigned char *buf, size_t size, void **state) {
    if (buf == NULL || state == NULL || size != sizeof(FmuSnapshot)) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "deserializeFMUState: NULL buffer or state pointer, or size %zu differs from %zu", size,
                sizeof(FmuSnapshot));
        return FMU_ERROR;
    }
    FmuSnapshot tmp;
    memcpy(&tmp, buf, sizeof tmp);
    if (!snapshot_valid(in, &tmp, "deserializeFMUState")) return FMU_ERROR;
    FmuSnapshot *s = (FmuSnapshot *)*state;
    if (s == NULL) {
        s = state_new(in);
        if (s == NULL) {
            fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "deserializeFMUState: out of memory");
            return FMU_ERROR;
        }
    }
    memcpy(s, &tmp, sizeof tmp);
    *state = s;
    return FMU_OK;
}

FmuStatus fmu_unsupported(Instance *in, const char *fn) {
    fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "%s is not supported: %s is a co-simulation FMU without %s", fn,
            MODEL_IDENTIFIER, "this capability");
    return FMU_ERROR;
}
