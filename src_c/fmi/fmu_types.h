/* Types shared by the generated variable table and the FMI adapters. Knows no FMI header. */
#ifndef FMU_TYPES_H
#define FMU_TYPES_H

#include <math.h>

typedef enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3, FMU_FATAL = 4 } FmuStatus;
typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN } VarType;
typedef enum { CA_PARAMETER, CA_CALCULATED_PARAMETER, CA_INPUT, CA_OUTPUT, CA_LOCAL } Causality;
typedef enum { VA_CONSTANT, VA_FIXED, VA_TUNABLE, VA_DISCRETE, VA_CONTINUOUS } Variability;

/* Life-cycle states common to FMI 2.0 and 3.0 co-simulation (Event Mode: FMI 3.0 with eventModeUsed only). */
typedef enum {
    LS_INSTANTIATED = 0,
    LS_INITIALIZATION_MODE,
    LS_EVENT_MODE,
    LS_STEP_MODE,
    LS_TERMINATED,
    LS_ERROR,
    LS_FATAL
} LifeState;

#define ST(x) (1u << (x))

/* The states in which a variable of causality `ca` and variability `va` may be set: inputs and tunable
 * parameters before termination, fixed parameters only before exitInitializationMode, nothing else ever.
 * The generated table holds it per variable (in VarFast.set_key, a constant expression); fmu_set decides with it. */
#define SET_STATES(ca, va)                                                                              \
    ((ca) == CA_INPUT || ((ca) == CA_PARAMETER && (va) == VA_TUNABLE)                                   \
         ? (ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE) | ST(LS_EVENT_MODE) | ST(LS_STEP_MODE))    \
         : (ca) == CA_PARAMETER ? (ST(LS_INSTANTIATED) | ST(LS_INITIALIZATION_MODE)) : 0u)
/* VarFast.set_key of a variable of type `t`: its SET_STATES in the type's byte (the states fit in 8 bits), so that
 * one AND with SET_KEY_OF(type, ST(state)) tests both that a set of `type` names a variable of that type and
 * that the variable may be set in `state`. */
#define SET_KEY(t, ca, va) (SET_STATES(ca, va) << (8u * (unsigned)(t)))
#define SET_KEY_OF(type, now) ((unsigned)(now) << (8u * (unsigned)(type)))

/* One row of an FMU's variable table (generated from fmus/<Name>/model.toml). */
typedef struct {
    const char *name;
    unsigned vr;             /* value reference */
    VarType type;
    Causality causality;
    Variability variability;
    double start;            /* start value (also for Integer and Boolean, exactly representable) */
    double min, max;         /* allowed range; -HUGE_VAL / HUGE_VAL when unbounded */
    int min_exclusive, max_exclusive;
    const char *unit;        /* SI unit, "" for Integer/Boolean */
    int rate_of;             /* index of the input whose rate [unit/s] this input is, or -1 */
    int rate_input;          /* index of the input that is this input's rate (its rate_of names this one), or -1 */
} VarInfo;

/* Per-variable facts of the FMI layer's common path, precomputed by the generator from the same row
 * (VAR_FAST[i] beside VAR_TABLE[i]); a value or call they refuse takes the path that checks and explains. */
typedef struct {
    double lo, hi;           /* x is finite and in range (min/max, exclusive ends) iff lo <= x <= hi */
    unsigned set_key;        /* SET_KEY(type, causality, variability): the states it may be set in, by type */
    VarType type;            /* (an Integer's values must also be integral) */
    int stale_in_step;       /* a set in Step Mode makes the outputs stale: a parameter, or an input some output
                              * depends on (model.toml depends_on) */
} VarFast;

#endif
