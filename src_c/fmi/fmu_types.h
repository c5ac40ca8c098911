/* Types shared by the generated variable table and the FMI adapters. Knows no FMI header. */
#ifndef FMU_TYPES_H
#define FMU_TYPES_H

#include <math.h>

typedef enum { FMU_OK = 0, FMU_WARNING = 1, FMU_DISCARD = 2, FMU_ERROR = 3, FMU_FATAL = 4 } FmuStatus;
typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN } VarType;
typedef enum { CA_PARAMETER, CA_CALCULATED_PARAMETER, CA_INPUT, CA_OUTPUT, CA_LOCAL } Causality;
typedef enum { VA_CONSTANT, VA_FIXED, VA_TUNABLE, VA_DISCRETE, VA_CONTINUOUS } Variability;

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
} VarInfo;

#endif
