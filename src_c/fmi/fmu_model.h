/* What every model's glue (fmus/<Name>/model.c) implements. The glue reads parameters and inputs from
 * in->v[IX_...], keeps its state in in->s, writes outputs (and only outputs: on a failed call the FMI layer
 * puts back the outputs alone) to in->v[IX_...], and reports problems with
 * fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, ...) naming the variable, its value and the allowed range.
 * Per-variable range checks (min/max/finite, from model.toml) are done before these are called. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include "fmu_instance.h"

/* Initial state and EVERY output at the start time from the variables in in->v: cross-parameter checks,
 * initial state, outputs. Called with in->s zeroed, in Initialization Mode on the first get after a set
 * (outputs are available there, as FMI requires) and by exitInitializationMode if something was set since;
 * so it must depend on in->v and in->time only. */
FmuStatus model_exit_init(Instance *in);
/* Advance from communication point t by h > 0 with the inputs now in in->v; update outputs. */
FmuStatus model_do_step(Instance *in, double t, double h);
/* Whether model_do_step(in, in->time, h) would change nothing now, neither in->s nor an output nor the log (a
 * sufficient test; 0 is always right): doStep then only advances the time, without the call and its output
 * checks. A model that has such a test defines MODEL_STEP_QUIET in its model_state.h and implements it in
 * model.c (with its model_do_step deciding by it); for the others it is 0. */
#ifdef MODEL_STEP_QUIET
int model_step_quiet(const Instance *in, double h);
#else
static inline int model_step_quiet(const Instance *in, double h) {
    (void)in;
    (void)h;
    return 0;
}
#endif
/* Inputs changed at the current communication point: update direct-feedthrough outputs (may do nothing). In
 * Step Mode it is called only after a set of a parameter or of an input some output depends on (model.toml
 * depends_on), before the next get or doStep. */
FmuStatus model_eval_outputs(Instance *in);
/* Whether model_eval_outputs would change nothing now (a sufficient test; 0 is always right): a get after a
 * set then skips the evaluation and its output checks (the outputs are those of the last good call). A model
 * that has such a test defines MODEL_OUTPUTS_CURRENT in its model_state.h and implements it in model.c (with
 * its model_eval_outputs deciding by it); for the others it is 0. */
#ifdef MODEL_OUTPUTS_CURRENT
int model_outputs_current(const Instance *in);
#else
static inline int model_outputs_current(const Instance *in) {
    (void)in;
    return 0;
}
#endif
/* The model's next time event: the earliest instant later than t [s] (beyond the model's own tolerance for
 * "now") at which it acts by itself -- a sample, a switch of its output -- or HUGE_VAL if it has none. An
 * importer that lands on these instants (FMI 3.0 event mode: nextEventTime, early return) sees every
 * action on time, whatever its communication grid. Pure: changes nothing. */
double model_next_event_time(const Instance *in, double t);
/* After an FMU state was restored into `in`: refresh pointers inside in->s (e.g. callback contexts). */
void model_rebind(Instance *in);

#endif
