/* FloatingOscillator glue: binds the variable table to the exact stick/slip core (floating_oscillator.h). */
#include <stdio.h>

#include "fmu_model.h"

static void on_event(void *ctx, double t, int old_mode, int new_mode) {
    fmu_log((Instance *)ctx, FMU_OK, LOG_EVENTS, "t = %.17g s: mass 1 %s -> %s", t, fr_mode_name(old_mode),
            fr_mode_name(new_mode));
}

/* The outputs the core's common step changes (FloatingOscillatorState.kinematics_only): all but mode, events
 * and t_event. */
static void publish_motion(Instance *in) {
    const FloatingOscillatorState *st = &in->s.st;
    const FloatingOscillatorParams *p = &in->s.p;
    in->v[IX_x1] = st->x1;
    in->v[IX_v1] = st->v1;
    in->v[IX_x2] = st->x2;
    in->v[IX_v2] = st->v2;
    in->v[IX_a1] = st->a1;
    in->v[IX_f] = st->f;
    in->v[IX_theta] = st->theta;
    in->v[IX_dtheta] = st->dtheta;
    in->v[IX_q] = st->q;
    in->v[IX_dq] = st->dq;
    in->v[IX_spring_force] = p->k * (st->x2 - st->x1) + p->c * (st->v2 - st->v1);
}

static void publish(Instance *in) {
    const FloatingOscillatorState *st = &in->s.st;
    publish_motion(in);
    in->v[IX_mode] = (double)st->mode;
    in->v[IX_events] = (double)st->events;
    in->v[IX_t_event] = st->events > 0 ? st->t_last_event : -1.0;
}

FmuStatus model_exit_init(Instance *in) {
    FloatingOscillatorParams *p = &in->s.p;
    p->m1 = in->v[IX_m1];
    p->m2 = in->v[IX_m2];
    p->k = in->v[IX_k];
    p->c = in->v[IX_c];
    p->fc = in->v[IX_fc];
    p->fs = in->v[IX_fs];
    p->b1 = in->v[IX_b1];
    char msg[256];
    if (fosc_check_params(p, msg, sizeof msg) != 0) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "exitInitializationMode: %s", msg);
        return FMU_ERROR;
    }
    fosc_init(&in->s.st, p, in->time, in->v[IX_x1_0], in->v[IX_v1_0], in->v[IX_x2_0], in->v[IX_v2_0], in->v[IX_u]);
    model_rebind(in);
    publish(in);
    return FMU_OK;
}

FmuStatus model_do_step(Instance *in, double t, double h) {
    /* the parameters are fixed after initialization: the core's own copy (in->s.p as fosc_init took it) */
    const int st = fosc_step(&in->s.st, &in->s.st.consts.par, t, h, in->v[IX_u], in->v[IX_du]);
    if (st != 0) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "doStep at t = %g s, h = %g s (u = %g N, du = %g N/s): %s", t, h,
                in->v[IX_u], in->v[IX_du], fr_status_text(st));
        return FMU_ERROR;
    }
    if (in->s.st.kinematics_only)
        publish_motion(in);
    else
        publish(in);
    return FMU_OK;
}

FmuStatus model_eval_outputs(Instance *in) {
    (void)in; /* no direct feedthrough: outputs change only by doStep */
    return FMU_OK;
}

/* No time events: stick/slip events are state events, located inside doStep (any step size is exact). */
double model_next_event_time(const Instance *in, double t) {
    (void)in;
    (void)t;
    return HUGE_VAL;
}

void model_rebind(Instance *in) {
    in->s.st.on_event = on_event;
    in->s.st.event_ctx = in;
}
