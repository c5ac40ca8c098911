/* The master's co-simulation loop in C, over FMUs that an importer (fmpy) has loaded and instantiated.
 * Only the FMUs' own exported FMI 2.0 / 3.0 functions are called, through function pointers taken from the
 * loaded libraries; nothing here knows a model, and nothing here decides anything: the plan
 * (frictionfmu/plan.py, marshalled by frictionfmu/native.py) holds the order, the links, the time grid,
 * the recorded points and the signal values. The call sequence is the one in plan.py's docstring:
 *   at every communication point n (t = times[n]):
 *     1. links: Gauss-Seidel: for each link in plan order, get the source (an output, or
 *        signal_values[signal][n]) and set the destination; Jacobi: every source first, then every set;
 *     2. if n is the next of record_at: row = t and the recorded variables, one get per variable;
 *     3. unless n is the last point, every FMU in step order does doStep(t, steps[n]).
 * With cut and event slaves (FMI 3.0 event mode), the loop also stops at the event slaves' announced time
 * events and iterates Event Mode there, exactly as plan.py's docstring says (fmx_run follows it line by
 * line; signal k at t in [times[n], times[n+1]) is signal_values[k][n] + signal_slopes[k][n] (t - times[n])).
 *
 * This header is also the cffi cdef: the Python side drops the lines that start with '#', and reads the
 * enum constants below (error kinds and places, coupling, variable types) from it. */
#ifndef FRICTIONFMU_NATIVE_LOOP_H
#define FRICTIONFMU_NATIVE_LOOP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Entry points of one argument, the same in FMI 2.0 and 3.0: reset, enter (FMI 2.0) / exit initialization mode. */
typedef int (*fmx_instance_fn)(void *c);

/* FMI 2.0 entry points (fmi2Status and fmi2Boolean are int, fmi2ValueReference is unsigned int). */
typedef int (*fmx2_setup_fn)(void *c, int tolerance_defined, double tolerance, double start_time,
                             int stop_time_defined, double stop_time);
typedef int (*fmx2_do_step_fn)(void *c, double t, double h, int no_set_prior);
typedef int (*fmx2_get_real_fn)(void *c, const unsigned int vr[], size_t nvr, double value[]);
typedef int (*fmx2_set_real_fn)(void *c, const unsigned int vr[], size_t nvr, const double value[]);
typedef int (*fmx2_get_int_fn)(void *c, const unsigned int vr[], size_t nvr, int value[]);
typedef int (*fmx2_set_int_fn)(void *c, const unsigned int vr[], size_t nvr, const int value[]);

/* FMI 3.0 entry points (fmi3Status is int, fmi3Boolean is bool, fmi3ValueReference is uint32_t). */
typedef int (*fmx3_enter_init_fn)(void *c, bool tolerance_defined, double tolerance, double start_time,
                                  bool stop_time_defined, double stop_time);
typedef int (*fmx3_do_step_fn)(void *c, double t, double h, bool no_set_prior, bool *event_handling_needed,
                               bool *terminate_simulation, bool *early_return, double *last_successful_time);
typedef int (*fmx3_get_f64_fn)(void *c, const uint32_t vr[], size_t nvr, double values[], size_t nvalues);
typedef int (*fmx3_set_f64_fn)(void *c, const uint32_t vr[], size_t nvr, const double values[], size_t nvalues);
typedef int (*fmx3_get_i32_fn)(void *c, const uint32_t vr[], size_t nvr, int32_t values[], size_t nvalues);
typedef int (*fmx3_set_i32_fn)(void *c, const uint32_t vr[], size_t nvr, const int32_t values[], size_t nvalues);
typedef int (*fmx3_get_bool_fn)(void *c, const uint32_t vr[], size_t nvr, bool values[], size_t nvalues);
typedef int (*fmx3_set_bool_fn)(void *c, const uint32_t vr[], size_t nvr, const bool values[], size_t nvalues);
typedef int (*fmx3_update_fn)(void *c, bool *discrete_states_need_update, bool *terminate_simulation,
                              bool *nominals_changed, bool *values_changed, bool *next_event_time_defined,
                              double *next_event_time);

/* Variable types (the master's "Real", "Integer", "Boolean"). */
enum { FMX_REAL = 0, FMX_INTEGER = 1, FMX_BOOLEAN = 2 };

/* Coupling of the loop (fmx_plan.coupling): the plan's "gauss-seidel" and "jacobi". */
enum { FMX_GAUSS_SEIDEL = 0, FMX_JACOBI = 1 };

/* Where an error happened (fmx_error.where): in the loop, then in the initialisation. */
enum {
    FMX_AT_NONE = 0,
    FMX_AT_LINK_GET = 1,
    FMX_AT_LINK_SET = 2,
    FMX_AT_RECORD = 3,
    FMX_AT_DO_STEP = 4,
    FMX_AT_RESET = 5,      /* index: slave */
    FMX_AT_START = 6,      /* index: start value */
    FMX_AT_SETUP = 7,      /* index: slave (fmi2SetupExperiment) */
    FMX_AT_ENTER_INIT = 8, /* index: slave */
    FMX_AT_INIT_LINK = 9,  /* index: initialisation link (its set) */
    FMX_AT_EXIT_INIT = 10, /* index: slave */
    FMX_AT_EVENT = 11,     /* index: slave; value: 1 enterEventMode, 2 updateDiscreteStates, 3 enterStepMode,
                              4 still needing updates after FMX_MAX_EVENT_ITERATIONS, 5 asked to terminate */
    FMX_AT_INIT_GET = 12   /* index: initialisation link (its get: outputs are available in Initialization Mode) */
};

/* updateDiscreteStates calls per event instant before the loop gives up (frictionfmu.fmu.MAX_EVENT_ITERATIONS). */
enum { FMX_MAX_EVENT_ITERATIONS = 100 };

/* What went wrong (fmx_error.kind). */
enum {
    FMX_OK = 0,
    FMX_FMI_STATUS = 1,   /* an FMI call returned a status above Warning (status holds it) */
    FMX_NOT_FINITE = 2,   /* a Real input would be set to a non-finite value */
    FMX_NOT_INTEGER = 3,  /* an Integer input would be set to a non-integral (or out-of-range) value */
    FMX_BAD_PLAN = 4      /* the plan is inconsistent (a missing function pointer, an index out of range) */
};

/* One instantiated, initialised FMU: its instance pointer and the entry points the plan needs. */
typedef struct {
    int fmi_version; /* 2 or 3 */
    void *component;
    fmx_instance_fn reset;
    fmx_instance_fn exit_init;
    fmx2_setup_fn setup2;
    fmx_instance_fn enter_init2;
    fmx3_enter_init_fn enter_init3;
    fmx2_do_step_fn do_step2;
    fmx2_get_real_fn get_real2;
    fmx2_set_real_fn set_real2;
    fmx2_get_int_fn get_int2;
    fmx2_set_int_fn set_int2;
    fmx2_get_int_fn get_bool2;
    fmx2_set_int_fn set_bool2;
    fmx3_do_step_fn do_step3;
    fmx3_get_f64_fn get_f64;
    fmx3_set_f64_fn set_f64;
    fmx3_get_i32_fn get_i32;
    fmx3_set_i32_fn set_i32;
    fmx3_get_bool_fn get_bool3;
    fmx3_set_bool_fn set_bool3;
    int event_mode;                 /* instantiated with eventModeUsed (FMI 3.0) */
    fmx_instance_fn enter_event3;   /* fmi3EnterEventMode */
    fmx3_update_fn update3;         /* fmi3UpdateDiscreteStates */
    fmx_instance_fn enter_step3;    /* fmi3EnterStepMode */
} fmx_slave;

/* A variable of one slave. */
typedef struct {
    int slave;
    uint32_t vr;
    int type;
} fmx_var;

/* dst <- src (an output), or dst <- signal_values[signal][n] when signal >= 0 (src is then unused). */
typedef struct {
    fmx_var src;
    int signal;
    fmx_var dst;
} fmx_link;

typedef struct {
    int n_slaves;
    const fmx_slave *slaves;
    int n_links;
    const fmx_link *links;        /* in propagation order */
    int coupling;                 /* FMX_GAUSS_SEIDEL or FMX_JACOBI */
    double *scratch;              /* n_links doubles (the sources read first under Jacobi) */
    int n_signals;
    const double *signal_values;  /* n_signals x (n_steps + 1), row-major: signal k at point n */
    int n_record;
    const fmx_var *record;
    int n_step;
    const int *step_order;        /* slave indices, in doStep order */
    int64_t n_steps;              /* communication points are n = 0 .. n_steps */
    const double *times;          /* n_steps + 1 communication points, s */
    const double *steps;          /* n_steps step sizes, s */
    int64_t n_rows;
    const int64_t *record_at;     /* the n_rows recorded points, increasing */
    const double *signal_slopes;  /* n_signals x (n_steps + 1): slope of signal k on [times[n], times[n+1]);
                                     NULL: all 0 */
    int cut;                      /* stop at the event slaves' time events */
    int n_event;
    const int *event_slaves;      /* slave indices, in order, driven in event mode */
    double *next_event;           /* n_slaves doubles: each slave's next time event, s (set by fmx_initialise) */
    double event_tol;             /* plan.EVENT_TOL */
    int record_events;            /* also a row at every event point between grid points */
    int64_t n_cap;                /* rows the output holds (>= n_rows); more are needed: fmx_run returns -2 */
} fmx_plan;

/* The initialisation, as frictionfmu.master.Master.run does it: optionally reset every slave (in order);
 * then for each slave in order its start values (one set each) and fmi2SetupExperiment +
 * fmi2EnterInitializationMode, or fmi3EnterInitializationMode (no tolerance, start times[0], stop if
 * has_stop); then for each slave in order its links (a source that cannot be read yet is skipped, keeping
 * the input's start value; signals at point 0) and exitInitializationMode. The slaves, the signal values
 * and the start time come from the loop's plan. */
typedef struct {
    int do_reset;
    int n_order;
    const int *order;         /* slave indices, dependency order */
    const int *start_first;   /* n_order + 1 offsets into starts, by order position */
    const fmx_var *starts;    /* the variables given start values, in call order */
    const double *start_values;
    const int *link_first;    /* n_order + 1 offsets into links, by order position */
    const fmx_link *links;
    int has_stop;
    double t_stop;
} fmx_init_plan;

/* Set on failure: the first error, where it happened and with which value. */
typedef struct {
    int kind;
    int status;
    int where;
    int index;  /* link, record or slave index, by where */
    int64_t n;  /* communication point */
    double t;
    double value;
} fmx_error;

/* Run the loop. out holds max(n_rows, n_cap) x (1 + n_record) doubles, row-major (time first). Returns the
 * number of rows written, -1 with *err filled in, or -2 if record_events needs more than n_cap rows. */
int64_t fmx_run(const fmx_plan *plan, double *out, fmx_error *err);

/* Initialise (see fmx_init_plan). Returns 0, or -1 with *err filled in. */
int fmx_initialise(const fmx_plan *plan, const fmx_init_plan *init, fmx_error *err);

/* n_steps doSteps of one slave from t0 with step h and nothing else (benchmarks of the FMU's own cost).
 * Returns 0, or -1 with *err filled in. */
int fmx_step_only(const fmx_slave *slave, double t0, double h, int64_t n_steps, fmx_error *err);

#endif
