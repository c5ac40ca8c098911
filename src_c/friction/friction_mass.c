/* FrictionMass: m x'' + b x' + f = u with stick/slip friction, exact stepping (see friction_mass.h). */
#include "friction_mass.h"

#include <float.h>
#include <math.h>

#include "fr_events.h"
#include "fr_modal.h"
#include "fr_params.h"

typedef struct {
    const FrictionMassState *s;
    const FrictionMassParams *p;
    double alpha, inv_m; /* b/m, 1/m */
    double tau, x, v, a; /* the last point evaluated (tau = NaN: none) */
} MassCtx;

/* fs = fc = 0: no dry friction, no events. */
static int frictionless(const FrictionMassParams *p) { return !(p->fs > 0.0); }

/* Coulomb friction while sliding, Budai & Kovacs (2017) Eq. 1: fc sgn(v) (0 if frictionless). */
static double friction_sliding(const FrictionMassState *s, const FrictionMassParams *p) {
    return frictionless(p) ? 0.0 : fr_coulomb(s->mode, p->fc);
}

/* Sliding phase from the segment origin, Budai & Kovacs (2017) Eq. 1 with f = fc sgn(v) constant:
 * m x'' + b x' = u0 + du t - fc sgn(v), in closed form. */
static void slide(const FrictionMassState *s, const MassCtx *c, double tau, double *x, double *v, double *a) {
    FrModalIncrement r;
    fr_modal_increment(c->alpha, 0.0, s->seg_v, s->seg_a0, s->seg_du * c->inv_m, tau, &r);
    *x = s->seg_x + r.dy;
    *v = s->seg_v + r.dv;
    *a = r.a;
}

/* Slip -> rest indicator: sgn(v0) v, negative once the velocity has fallen through zero. */
static void slide_indicator(void *ctx, double tau, double *g, double *dg) {
    MassCtx *c = ctx;
    slide(c->s, c, tau, &c->x, &c->v, &c->a);
    c->tau = tau;
    g[0] = (double)c->s->mode * c->v;
    dg[0] = (double)c->s->mode * c->a;
}

/* Mode of the mass at rest under input u, du (Budai & Kovacs 2017, Eq. 1 at v = 0: hold = u). */
static FrictionMode at_rest(const FrictionMassParams *p, double u, double du) {
    return fr_mode_at_rest(u, du, p->fs, FR_TOL_REL * (p->fs + fabs(u)));
}

/* Mode change at time t: count it and report it (old -> new) to the callback. */
static void set_mode(FrictionMassState *s, double t, FrictionMode m) {
    if (m == s->mode) return;
    const FrictionMode old = s->mode;
    s->mode = m;
    s->events += 1;
    s->t_last_event = t;
    if (s->on_event != NULL) s->on_event(s->event_ctx, t, (int)old, (int)m);
}

/* New segment origin at time t: the current (x, v) and mode, input u0 + du (t' - t). */
static void begin_segment(FrictionMassState *s, const FrictionMassParams *p, double t, double u0, double du) {
    s->seg_t = t;
    s->seg_x = s->x;
    s->seg_u = u0;
    s->seg_du = du;
    s->seg_tol = FR_TOL_REL * (p->fs + fabs(u0));
    s->ind_tau = NAN;
    if (s->mode == FR_STUCK) {
        s->v = 0.0;
        s->seg_v = 0.0;
        s->seg_a0 = 0.0;
        return;
    }
    s->seg_v = s->v;
    double a0 = (u0 - p->b * s->v - friction_sliding(s, p)) / p->m;
    /* sliding off from rest with a net force inside the round-off band (fs == fc): start at zero acceleration */
    if (!frictionless(p) && s->v == 0.0 && (double)s->mode * a0 < 0.0) a0 = 0.0;
    s->seg_a0 = a0;
    s->ind_tau = 0.0; /* the slip indicator at the origin */
    s->ind_g = (double)s->mode * s->v;
    s->ind_dg = (double)s->mode * a0;
}

/* Next event in (ta, tb] of segment time: velocity zero while sliding (bracketed, Brent), or break-away
 * while stuck, where |u0 + du t| reaches fs (closed form). */
static int next_event(const FrictionMassState *s, const FrictionMassParams *p, MassCtx *c, double ta, double tb,
                      double *tau) {
    if (frictionless(p) || !(tb > ta)) return 0;
    if (s->mode == FR_STUCK) {
        if (s->seg_du == 0.0) return 0;
        const double te = (copysign(p->fs + s->seg_tol, s->seg_du) - s->seg_u) / s->seg_du;
        if (!(te <= tb)) return 0;
        *tau = te < ta ? ta : te;
        return 1;
    }
    const int cached = s->ind_tau == ta;
    int which;
    return fr_first_event(slide_indicator, c, 1, ta, tb, INFINITY, 2.0 * DBL_EPSILON * fabs(s->seg_t),
                          cached ? &s->ind_g : NULL, cached ? &s->ind_dg : NULL, tau, &which);
}

/* Outputs at time t of the current segment (from the last evaluated point if that is where it was). */
static void evaluate(FrictionMassState *s, const FrictionMassParams *p, const MassCtx *c, double t) {
    const double tau = t - s->seg_t;
    s->t = t;
    s->u = s->seg_u + s->seg_du * tau;
    if (s->mode == FR_STUCK) {
        s->x = s->seg_x;
        s->v = 0.0;
        s->a = 0.0;
        s->f = s->u;
        return;
    }
    if (c->tau == tau) {
        s->x = c->x;
        s->v = c->v;
        s->a = c->a;
    } else {
        slide(s, c, tau, &s->x, &s->v, &s->a);
    }
    s->f = friction_sliding(s, p);
    s->ind_tau = tau; /* the slip indicator there, for the next step */
    s->ind_g = (double)s->mode * s->v;
    s->ind_dg = (double)s->mode * s->a;
}

/* Parameter ranges of Budai & Kovacs (2017) Eq. 1: m > 0; b, fc >= 0; fs >= fc. */
int frmass_check_params(const FrictionMassParams *p, char *msg, size_t msg_len) {
    if (fr_check_lower_bound("m", p->m, 0.0, NULL, 1, "kg", msg, msg_len)) return 1;
    if (fr_check_lower_bound("b", p->b, 0.0, NULL, 0, "N s/m", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fc", p->fc, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, p->fc, "fc", 0, "N", msg, msg_len)) return 1;
    return fr_params_ok(msg, msg_len);
}

/* Initial mode from v0 and, at rest, from u0 (Kim & Singh 2005, Eq. 3). */
void frmass_init(FrictionMassState *s, const FrictionMassParams *p, double t0, double x0, double v0, double u0) {
    s->t = t0;
    s->x = x0;
    s->v = v0;
    s->events = 0;
    s->t_last_event = NAN;
    s->on_event = NULL;
    s->event_ctx = NULL;
    if (frictionless(p))
        s->mode = (v0 < 0.0 || (v0 == 0.0 && u0 < 0.0)) ? FR_SLIDING_BACKWARD : FR_SLIDING_FORWARD;
    else if (v0 > 0.0)
        s->mode = FR_SLIDING_FORWARD;
    else if (v0 < 0.0)
        s->mode = FR_SLIDING_BACKWARD;
    else
        s->mode = at_rest(p, u0, 0.0);
    begin_segment(s, p, t0, u0, 0.0);
    const MassCtx c = {s, p, p->b / p->m, 1.0 / p->m, NAN, 0.0, 0.0, 0.0};
    evaluate(s, p, &c, t0);
}

/* One communication step of Budai & Kovacs (2017) Eq. 1 under an affine input, through all events. */
int frmass_step(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h, double u0, double du) {
    if (!isfinite(t_start) || !isfinite(h) || !(h > 0.0) || !isfinite(u0) || !isfinite(du)) return FR_ERR_INPUT;
    const double t_end = t_start + h;
    if (du != 0.0 || s->seg_du != 0.0 || u0 != s->seg_u) { /* input changed: new segment, re-decide at rest */
        s->t = t_start;
        if (!frictionless(p) && (s->mode == FR_STUCK || s->v == 0.0)) {
            s->v = 0.0;
            set_mode(s, t_start, at_rest(p, u0, du));
        }
        begin_segment(s, p, t_start, u0, du);
    }
    double t = t_start;
    int status = FR_OK;
    MassCtx c = {s, p, p->b / p->m, 1.0 / p->m, NAN, 0.0, 0.0, 0.0};
    for (int n = 0;; ++n) {
        double tau;
        c.tau = NAN;
        if (!next_event(s, p, &c, t - s->seg_t, t_end - s->seg_t, &tau)) break;
        if (n >= FR_MAX_EVENTS_PER_STEP) {
            status = FR_ERR_TOO_MANY_EVENTS;
            break;
        }
        double t_ev = s->seg_t + tau;
        t_ev = t_ev > t_end ? t_end : (t_ev < t ? t : t_ev);
        const double u_ev = s->seg_u + s->seg_du * tau;
        if (s->mode != FR_STUCK) {
            double v, a;
            slide(s, &c, tau, &s->x, &v, &a);
        }
        s->v = 0.0; /* the event state: at rest */
        s->t = t_ev;
        set_mode(s, t_ev, at_rest(p, u_ev, s->seg_du));
        begin_segment(s, p, t_ev, u_ev, s->seg_du);
        t = t_ev;
    }
    evaluate(s, p, &c, status == FR_OK ? t_end : t);
    if (status == FR_OK && !(isfinite(s->x) && isfinite(s->v))) status = FR_ERR_NONFINITE;
    return status;
}
