/* SampledPController: the law's parameters and the sampling clock. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
#include "sampled_p.h"
/* model.c implements model_outputs_current and model_step_quiet (fmu_model.h) */
#define MODEL_OUTPUTS_CURRENT 1
#define MODEL_STEP_QUIET 1
typedef struct {
    SampledPParams p;
    double t0;          /* [s] time of sample 0 */
    double j_next;      /* index of the next sampling instant (an integer, kept as double for state copy) */
    double t_due;       /* [s] t0 + j_next tau - 1e-9 tau: a time before it takes no sample (kept with j_next) */
    double u_hold;      /* output being held [N] */
    double u_pending;   /* value computed at the last sample, applied at the next one when delay = 1 [N] */
    double x_sampled;   /* [m] */
    double samples;
    double t_last;        /* [s] time of the last sample */
    double u_hold_before, u_pending_before, j_before; /* before the last sample (it is retaken if x changes then) */
    int warned;
} ModelState;
#endif
