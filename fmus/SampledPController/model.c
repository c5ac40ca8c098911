/* SampledPController glue: samples x at t_j = t0 + j tau and holds u (Budai & Kovacs 2017, Eq. 1). */
#include <math.h>

#include "fmu_model.h"

static void read_params(Instance *in) {
    SampledPParams *p = &in->s.p;
    p->kp = in->v[IX_kp];
    p->kd = in->v[IX_kd];
    p->tau = in->v[IX_tau];
    p->x_ref = in->v[IX_x_ref];
    p->u_max = in->v[IX_u_max];
    p->q = in->v[IX_q];
    p->delay = (int)in->v[IX_delay];
}

static void publish(Instance *in) {
    in->v[IX_u] = in->s.u_hold;
    in->v[IX_x_sampled] = in->s.x_sampled;
    in->v[IX_samples] = in->s.samples;
}

/* The next sampling instant is t_j, j = `j`: kept with the time before which maybe_sample takes no sample
 * (the same numbers as its own test, t < t_next - eps). */
static void set_next(ModelState *s, double j) {
    s->j_next = j;
    s->t_due = (s->t0 + j * s->p.tau) - 1e-9 * s->p.tau;
}

/* Whether maybe_sample(in, new_inputs) would do nothing now: no sample due (t < t_due) and none to retake (a
 * retake needs new inputs at the instant of the last sample). A sufficient test on the numbers maybe_sample
 * decides with, so that the common call (between samples) costs two comparisons. */
static int nothing_due(const Instance *in, int new_inputs) {
    const ModelState *s = &in->s;
    const double t = in->time;
    return t < s->t_due && !(new_inputs && s->samples > 0.0 && fabs(t - s->t_last) <= 1e-9 * s->p.tau);
}

/* Take the sample due at the current communication point, if any. The sample of t_j is a function of the
 * input x at t_j, and the input at a communication point is the last value set there (FMI: a set in Step
 * Mode sets the input at the current communication point; one set in Initialization Mode holds at the start
 * time until it is set again). So while the FMU is still at the instant of its last sample, inputs set since
 * (new_inputs) make it take that sample again from them: u(t_j) = f(x(t_j)) whenever and however often the
 * importer sets x before doStep leaves t_j, and a get only observes. With FMI 3.0 Event Mode the sample is a
 * discrete state: it is retaken only in Event Mode (the event iteration), a set in Step Mode changes nothing. */
static void maybe_sample(Instance *in, int new_inputs) {
    ModelState *s = &in->s;
    double t = in->time;
    double eps = 1e-9 * s->p.tau;
    int may_retake = !in->event_mode_used || in->state == LS_EVENT_MODE, retake = 0;
    if (new_inputs && may_retake && s->samples > 0.0 && fabs(t - s->t_last) <= eps) {
        s->u_hold = s->u_hold_before;
        s->u_pending = s->u_pending_before;
        set_next(s, s->j_before);
        s->samples -= 1.0;
        retake = 1;
    }
    double t_next = s->t0 + s->j_next * s->p.tau;
    if (t < t_next - eps) return;
    s->u_hold_before = s->u_hold;
    s->u_pending_before = s->u_pending;
    s->j_before = s->j_next;
    s->t_last = t;
    if (t > t_next + eps && !s->warned) {
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "sampling instant t_j = %.9g s falls between communication points; sampling at t = %.9g s instead "
                "(choose a communication step that divides tau = %g s for exact sampling; warned once)",
                t_next, t, s->p.tau);
        s->warned = 1;
    }
    read_params(in); /* tunable gains take effect at the next sample */
    double u = sampled_p_law(&s->p, in->v[IX_x], in->v[IX_v]);
    if (s->p.delay == 1) {
        s->u_hold = s->u_pending;
        s->u_pending = u;
    } else {
        s->u_hold = u;
    }
    s->x_sampled = sampled_p_quantise(&s->p, in->v[IX_x]);
    s->samples += 1.0;
    set_next(s, floor((t - s->t0) / s->p.tau + 1e-9) + 1.0);
    if (fmu_log_on(in, LOG_EVENTS)) { /* tested first: a variadic call costs its register spills even unlogged */
        if (retake) /* logged once as taken, then as retaken (the log shows which x it now holds) */
            fmu_log(in, FMU_OK, LOG_EVENTS, "t = %.17g s: x set again, sample %.0f retaken: x = %.17g, u = %.17g", t,
                    s->samples - 1.0, in->v[IX_x], s->u_hold);
        else
            fmu_log(in, FMU_OK, LOG_EVENTS, "sample %.0f at t = %.17g s: x = %.17g, u = %.17g", s->samples - 1.0, t,
                    in->v[IX_x], s->u_hold);
    }
    publish(in);
}

FmuStatus model_exit_init(Instance *in) {
    read_params(in);
    char msg[256];
    if (sampled_p_check(&in->s.p, msg, sizeof msg) != 0) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "exitInitializationMode: %s", msg);
        return FMU_ERROR;
    }
    in->s.t0 = in->time;
    set_next(&in->s, 0.0);
    in->s.u_hold = in->s.u_pending = 0.0;
    in->s.samples = 0.0;
    in->s.warned = 0;
    maybe_sample(in, 0);
    publish(in);
    return FMU_OK;
}

/* New inputs at the current communication point change the outputs only through a sample due or retaken. */
int model_outputs_current(const Instance *in) { return nothing_due(in, 1); }

FmuStatus model_eval_outputs(Instance *in) {
    if (!model_outputs_current(in)) maybe_sample(in, 1);
    return FMU_OK;
}

/* A step longer than tau is warned of once. */
static int step_warns(const Instance *in, double h) { return h > in->s.p.tau * (1.0 + 1e-9) && !in->s.warned; }

/* No warning due and no sample due (between samples): the step changes nothing. */
int model_step_quiet(const Instance *in, double h) { return !step_warns(in, h) && nothing_due(in, 0); }

FmuStatus model_do_step(Instance *in, double t, double h) {
    (void)t;
    if (step_warns(in, h)) {
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "communication step %g s is longer than the sampling period tau = %g s: samples in between are "
                "skipped (warned once)",
                h, in->s.p.tau);
        in->s.warned = 1;
    }
    if (!nothing_due(in, 0)) maybe_sample(in, 0); /* the sample due now, if no get has taken it yet */
    return FMU_OK;
}

/* Time events: the sampling instants t_j = t0 + j tau (the first one later than t, with maybe_sample's
 * tolerance 1e-9 tau for "now"). */
double model_next_event_time(const Instance *in, double t) {
    const ModelState *s = &in->s;
    if (!(s->p.tau > 0.0)) return HUGE_VAL; /* not initialised */
    double j = floor((t - s->t0) / s->p.tau + 1e-9) + 1.0;
    const double eps = 1e-9 * s->p.tau;
    while (s->t0 + j * s->p.tau <= t + eps) j += 1.0;
    return s->t0 + j * s->p.tau;
}

void model_rebind(Instance *in) { (void)in; }
