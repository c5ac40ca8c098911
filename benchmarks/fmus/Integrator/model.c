/* Integrator: x' = u, exact for an input held over the step (the benchmarks' floor). */
#include "fmu_model.h"

FmuStatus model_exit_init(Instance *in) {
    in->v[IX_x] = in->v[IX_x0];
    return FMU_OK;
}

FmuStatus model_do_step(Instance *in, double t, double h) {
    (void)t;
    in->v[IX_x] += in->v[IX_u] * h;
    return FMU_OK;
}

FmuStatus model_eval_outputs(Instance *in) {
    (void)in;
    return FMU_OK;
}

/* No time events. */
double model_next_event_time(const Instance *in, double t) {
    (void)in;
    (void)t;
    return HUGE_VAL;
}

void model_rebind(Instance *in) { (void)in; }
