/* The one instance model under both FMI adapters: life cycle, logging, variable store, FMU state.
 *
 * Every FMU is compiled from the same files: the generated model_vars.h (variable table), the model's
 * model_state.h (its internal state struct) and model.c (the glue to a C core, see fmu_model.h), this
 * instance model, and ONE adapter (fmi2_adapter.c or fmi3_adapter.c). No model code knows the FMI version.
 */
#ifndef FMU_INSTANCE_H
#define FMU_INSTANCE_H

#include <stddef.h>
#include <stdint.h>
#include "fmu_types.h"
#include "model_vars.h"
#include "model_state.h"

typedef enum { LOG_EVENTS = 0, LOG_STATUS_WARNING, LOG_STATUS_ERROR, LOG_CALLS, N_LOG_CATEGORIES } LogCategory;

/* Logger installed by the adapter: message is already formatted. */
typedef void (*FmuLogFn)(void *env, const char *instance_name, FmuStatus status, const char *category,
                         const char *message);
typedef void *(*FmuAllocFn)(void *env, size_t n);
typedef void (*FmuFreeFn)(void *env, void *p);

typedef struct Instance {
    char *name;                       /* instance name (owned) */
    FmuLogFn log;                     /* may be NULL */
    void *log_env;
    FmuAllocFn alloc;                 /* memory for FMU states (adapter-provided) */
    FmuFreeFn dealloc;
    void *mem_env;
    int logging_on;
    int category_on[N_LOG_CATEGORIES];
    LifeState state;
    double t_start, t_stop;           /* [s] */
    int has_stop;
    double time;                      /* current communication point [s] */
    double t_base;                    /* time = t_base + n_steps * h_last, kept exact (no drift) */
    uint64_t n_steps;
    double h_last;                    /* [s] */
    int dirty;                        /* inputs changed since outputs were last evaluated */
    int event_mode_used;              /* FMI 3.0: the importer uses Event Mode (time events, nextEventTime) */
    int early_return_allowed;         /* FMI 3.0: doStep may stop early at a time event */
    double v[N_VARS];                 /* every variable, indexed by IX_<name> */
    ModelState s;                     /* the model's internal state */
    void *states;                     /* FMU states this instance allocated and nobody freed yet (freed with it) */
} Instance;

/* A saved FMU state (FMI getFMUState / serialize): plain data, relocatable. `checksum` (FNV-1a over every
 * other byte) makes setFMUState / deserializeFMUState reject corrupted bytes instead of restoring them. */
typedef struct {
    uint32_t magic;
    uint32_t size;
    uint64_t token_hash;
    uint64_t checksum;
    LifeState state;
    double time, t_base, h_last;
    uint64_t n_steps;
    int dirty;
    double v[N_VARS];
    ModelState s;
} FmuSnapshot;

/* --- services for the adapters --- */
Instance *fmu_instantiate(const char *name, const char *token, FmuLogFn log, void *log_env, FmuAllocFn alloc,
                          FmuFreeFn dealloc, void *mem_env, int logging_on);
void fmu_free(Instance *in);
/* printf-checked format; under mingw the FMUs use mingw's C99 stdio (__USE_MINGW_ANSI_STDIO, see
 * CMakeLists.txt), whose format rules are GNU's, not msvcrt's (which lacks %zu) */
#if defined(__MINGW32__)
#define FMU_PRINTF_FORMAT(f, a) __attribute__((format(gnu_printf, f, a)))
#elif defined(__GNUC__)
#define FMU_PRINTF_FORMAT(f, a) __attribute__((format(printf, f, a)))
#else
#define FMU_PRINTF_FORMAT(f, a)
#endif
/* The FMI layer's inlining hints (GCC and Clang; plain C elsewhere): FMU_NOINLINE keeps a slow path out of its
 * caller, FMU_COLD also marks it unlikely (a path taken only with logging on). */
#if defined(__GNUC__)
#define FMU_NOINLINE __attribute__((noinline))
#define FMU_COLD __attribute__((cold, noinline))
#else
#define FMU_NOINLINE
#define FMU_COLD
#endif
void fmu_log(const Instance *in, FmuStatus status, LogCategory cat, const char *fmt, ...) FMU_PRINTF_FORMAT(4, 5);
FmuStatus fmu_set_debug_logging(Instance *in, int on, size_t n, const char *const categories[]);
/* Whether a message of category `cat` at status OK reaches the logger (errors and warnings always do): the
 * adapters test it before logging a call, so a call costs two loads when logCalls is off. */
static inline int fmu_log_on(const Instance *in, LogCategory cat) {
#if defined(__GNUC__)
    return __builtin_expect(in->logging_on && in->category_on[cat], 0);
#else
    return in->logging_on && in->category_on[cat];
#endif
}
/* Log the call of `fn` (category logCalls): the adapters call it when fmu_log_on(in, LOG_CALLS), out of line
 * (cold), so that a call with logCalls off costs two loads and no register saves. */
FMU_COLD void fmu_log_call(const Instance *in, const char *fn);
/* Log that `fn` is not allowed in the current state; returns 0. */
int fmu_refused(Instance *in, const char *fn);
/* Check that `fn` may be called in the current state; the mask has bit (1 << LifeState) set for allowed states. */
static inline int fmu_allowed(Instance *in, const char *fn, unsigned mask) {
    return (mask & ST(in->state)) ? 1 : fmu_refused(in, fn);
}
FmuStatus fmu_setup(Instance *in, double t_start, int has_stop, double t_stop);
FmuStatus fmu_enter_init(Instance *in);
FmuStatus fmu_exit_init(Instance *in);
FmuStatus fmu_do_step(Instance *in, double t, double h);
/* Event Mode (FMI 3.0 co-simulation with eventModeUsed): enter it from Step Mode; in it, take the actions
 * due at the current time with the inputs now set (model_eval_outputs) and report the next time event
 * (model_next_event_time; *next_defined = 0 if none); leave it for Step Mode. */
FmuStatus fmu_enter_event_mode(Instance *in);
FmuStatus fmu_update_discrete_states(Instance *in, int *next_defined, double *next_time);
FmuStatus fmu_enter_step_mode(Instance *in);
/* A step from t of size h as an importer using event mode should take it: *h_taken = h, or the distance to
 * the model's next time event if that lies inside the step and early return is allowed; *event_at_end = 1 if
 * a time event falls on the end of the step taken. */
void fmu_event_step(const Instance *in, double t, double h, double *h_taken, int *early, int *event_at_end);
FmuStatus fmu_terminate(Instance *in);
FmuStatus fmu_reset(Instance *in);
FmuStatus fmu_get(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n, double out[]);
FmuStatus fmu_set(Instance *in, const char *fn, VarType type, const unsigned vr[], size_t n, const double val[]);
FmuStatus fmu_set_input_rate(Instance *in, unsigned vr, int order, double value);
FmuStatus fmu_get_state(Instance *in, void **state);
FmuStatus fmu_set_state(Instance *in, const void *state);
FmuStatus fmu_free_state(Instance *in, void **state);
size_t fmu_serialized_size(void);
FmuStatus fmu_serialize(Instance *in, const void *state, unsigned char *buf, size_t size);
FmuStatus fmu_deserialize(Instance *in, const unsigned char *buf, size_t size, void **state);
FmuStatus fmu_unsupported(Instance *in, const char *fn);

#define ST_ANY                                                                                                    \
    (ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) | ST(LS_STEP_MODE) | ST(LS_TERMINATED) | \
     ST(LS_ERROR))

#endif
