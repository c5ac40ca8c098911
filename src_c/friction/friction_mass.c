/* FrictionMass: m x'' + b x' + f = u with stick/slip friction, exact stepping (see friction_mass.h). */
#include "friction_mass.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fr_compiler.h"
#include "fr_events.h"
#include "fr_events_inline.h"
#include "fr_modal.h"
#include "fr_params.h"

typedef struct {
    const FrictionMassState *s;
    const FrictionMassParams *p;
    double tau;         /* the last point evaluated (NaN: none) */
    FrModalIncrement r; /* its increments from the origin */
} MassCtx;

/* fs = fc = 0: no dry friction, no events. */
static int frictionless(const FrictionMassParams *p) { return !(p->fs > 0.0); }

/* Coulomb friction while sliding, Budai & Kovacs (2017) Eq. 1: fc sgn(v) (0 if frictionless). */
static double friction_sliding(const FrictionMassState *s, const FrictionMassParams *p) {
    return frictionless(p) ? 0.0 : fr_coulomb(s->mode, p->fc);
}

/* Whether two parameter sets are the same, bit for bit (what memcmp decides, in four integer comparisons). */
static int same_bits(double a, double b) {
    uint64_t x, y;
    memcpy(&x, &a, sizeof x);
    memcpy(&y, &b, sizeof y);
    return x == y;
}

static int same_params(const FrictionMassParams *a, const FrictionMassParams *b) {
    return same_bits(a->m, b->m) & same_bits(a->b, b->b) & same_bits(a->fc, b->fc) & same_bits(a->fs, b->fs);
}

/* alpha = b/m and 1/m, derived again only when the parameters differ from those they were derived from
 * (then the cached coefficients go too). Returns 1 if they were derived. */
static int derive_constants(FrictionMassState *s, const FrictionMassParams *p) {
    if (same_params(&s->par, p)) return 0;
    s->par = *p;
    s->alpha = p->b / p->m;
    s->inv_m = 1.0 / p->m;
    s->phi_h.t = NAN; /* for another alpha */
    return 1;
}

/* Sliding phase from the segment origin, Budai & Kovacs (2017) Eq. 1 with f = fc sgn(v) constant:
 * m x'' + b x' = u0 + du t - fc sgn(v), in closed form, as increments from the origin. Over tau = h (a
 * segment that began at the step's start) with the cached coefficients: the same numbers, computed once. */
static void slide(const FrictionMassState *s, double tau, FrModalIncrement *r) {
    const double f1 = s->seg_du * s->inv_m;
    if (tau == s->phi_h.t)
        fr_modal_apply(&s->phi_h, s->seg_v, s->seg_a0, f1, r);
    else
        fr_modal_increment(s->alpha, 0.0, s->seg_v, s->seg_a0, f1, tau, r);
}

/* Slip -> rest indicator: sgn(v0) v, negative once the velocity has fallen through zero. */
static void slide_indicator(void *ctx, double tau, double *g, double *dg) {
    MassCtx *c = ctx;
    slide(c->s, tau, &c->r);
    c->tau = tau;
    g[0] = (double)c->s->mode * (c->s->seg_v + c->r.dv);
    dg[0] = (double)c->s->mode * c->r.a;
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

/* At rest at time t: held where the segment began, by the holding force u (Budai & Kovacs 2017, Eq. 1). */
static void rest(FrictionMassState *s, double t) {
    s->t = t;
    s->x = s->seg_x;
    s->v = 0.0;
    s->a = 0.0;
    s->f = s->u;
    s->seg_dx = s->seg_dv = 0.0;
}

/* Outputs at time t, segment time tau, of the current segment (from the last evaluated point if that is
 * where it was). */
static void evaluate(FrictionMassState *s, const FrictionMassParams *p, MassCtx *c, double t, double tau) {
    s->u = s->seg_u + s->seg_du * tau;
    s->n_prop = 0;
    if (s->mode == FR_STUCK) {
        rest(s, t);
        return;
    }
    if (c->tau != tau) {
        slide(s, tau, &c->r);
        c->tau = tau;
    }
    s->t = t;
    s->seg_dx = c->r.dy;
    s->seg_dv = c->r.dv;
    s->x = s->seg_x + c->r.dy;
    s->v = s->seg_v + c->r.dv;
    s->a = c->r.a;
    s->f = friction_sliding(s, p);
    s->ind_tau = tau; /* the slip indicator there, for the next step */
    s->ind_g = (double)s->mode * s->v;
    s->ind_dg = (double)s->mode * s->a;
}

/* One step h of a sliding segment under the same constant input, propagated from the step's start (x, v, a)
 * with the cached coefficients instead of from the origin. Exact in exact arithmetic, since the closed form
 * composes (e^((tau + h)A) = e^(hA) e^(tau A)); in floating point each step adds a few ulps, so at most
 * FR_MODAL_REANCHOR steps in a row are propagated and the next is evaluated from the origin again. Returns
 * 0 (state untouched) when the step might hold an event: then it is taken from the origin with the event
 * search. No event is possible when sgn(v) v stays above the round-off margin at both ends and sgn(v) a does
 * not turn from - to + (the test fr_first_event makes on one sub-interval): with du = 0 the acceleration
 * a0 e^(-alpha t) keeps its sign, so v is monotone between the two ends. The margin, FR_MODAL_PROP_ULPS ulps
 * of |v| at the origin and now and of |a| times the step's end time (the rounding of the time grid), covers
 * what FR_MODAL_REANCHOR propagated steps can differ from the origin's closed form (measured: < 10 ulps). */
static ALWAYS_INLINE int propagate(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h) {
    const double t_end = t_start + h;
    if (s->n_prop >= FR_MODAL_REANCHOR || !(fabs(t_start - s->t) <= 4.0 * DBL_EPSILON * fabs(t_start))) return 0;
    /* fr_modal_apply(&s->phi_h, v, a, 0, r) written out: the closed form over h from (v, a), input constant */
    const double dv_h = h * (s->phi_h.s1 * s->a);
    const double dx_h = h * (s->v + h * (s->phi_h.s2 * s->a));
    const double a = s->a - s->alpha * dv_h;
    const double dv = s->seg_dv + dv_h, v = s->seg_v + dv;
    if (!frictionless(p)) {
        const double sg = (double)s->mode;
        const double scale = fabs(s->seg_v) + fabs(v) + (fabs(s->a) + fabs(a)) * fabs(t_end);
        const double margin = FR_MODAL_PROP_ULPS * DBL_EPSILON * scale;
        if (!(sg * s->v > margin && sg * v > margin) || (sg * s->a < 0.0 && sg * a > 0.0)) return 0;
    }
    s->seg_dx += dx_h;
    s->seg_dv = dv;
    s->t = t_end;
    s->x = s->seg_x + s->seg_dx;
    s->v = v;
    s->a = a;
    s->ind_tau = NAN; /* the next step from the origin evaluates the indicator there afresh */
    s->n_prop += 1;
    return 1;
}

/* A step of a sliding segment under the same constant input that propagate refused (every FR_MODAL_REANCHOR
 * steps, or near a possible event), taken as step_any takes it when its event search finds nothing, without
 * that search's machinery: the same indicator evaluations and the same decisions as fr_first_event on (ta, tb]
 * (one sub-interval, kappa = 0): g(ta) >= 0 (the cached value if there is one), g(tb) >= 0 and no interior dip
 * (dg from - to + with a slope that matters), then the outputs at tb from those numbers. So the result is
 * step_any's bit for bit. Returns -1 (state untouched) when any of these says "maybe an event": then step_any
 * searches. */
static NOINLINE int slide_without_event(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h) {
    const double t_end = t_start + h;
    const double tb = s->seg_t == t_start ? h : t_end - s->seg_t, ta = t_start - s->seg_t;
    if (frictionless(p) || !(tb > ta)) return -1;
    MassCtx c = {s, p, NAN, {0.0, 0.0, 0.0, 0.0, 0}};
    double ga, dga, gb, dgb;
    if (s->ind_tau == ta) {
        ga = s->ind_g;
        dga = s->ind_dg;
    } else {
        slide_indicator(&c, ta, &ga, &dga);
    }
    if (ga < 0.0) return -1;
    slide_indicator(&c, tb, &gb, &dgb);
    if (gb < 0.0 || fr_may_dip(ta, ga, dga, tb, dgb)) return -1;
    s->kinematics_only = 0;
    evaluate(s, p, &c, t_end, tb);
    return isfinite(s->x) && isfinite(s->v) ? FR_OK : FR_ERR_NONFINITE;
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
    s->par.m = NAN;
    s->kinematics_only = 0;
    derive_constants(s, p);
    if (frictionless(p))
        s->mode = (v0 < 0.0 || (v0 == 0.0 && u0 < 0.0)) ? FR_SLIDING_BACKWARD : FR_SLIDING_FORWARD;
    else if (v0 > 0.0)
        s->mode = FR_SLIDING_FORWARD;
    else if (v0 < 0.0)
        s->mode = FR_SLIDING_BACKWARD;
    else { /* at rest: stuck, or a breakaway at t0 counted as the event it is (as when u0 arrives at t0 later) */
        s->mode = FR_STUCK;
        set_mode(s, t0, at_rest(p, u0, 0.0));
    }
    begin_segment(s, p, t0, u0, 0.0);
    MassCtx c = {s, p, NAN, {0.0, 0.0, 0.0, 0.0, 0}};
    evaluate(s, p, &c, t0, 0.0);
}

/* One communication step of Budai & Kovacs (2017) Eq. 1 under an affine input, through all events: every
 * case, with the checks of the arguments (frmass_step tries the common one first). */
static NOINLINE int step_any(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h, double u0,
                             double du) {
    if (!isfinite(t_start) || !isfinite(h) || !(h > 0.0) || !isfinite(u0) || !isfinite(du)) return FR_ERR_INPUT;
    s->kinematics_only = 0; /* (also when it ends as the common step does: the outputs are then rewritten alike) */
    const int new_params = derive_constants(s, p); /* (not in FMI) they take effect from t_start */
    if (new_params) s->n_prop = 0;                   /* the state as it is: the new segment's origin */
    const double t_end = t_start + h;
    const int same_input = !new_params && du == 0.0 && s->seg_du == 0.0 && u0 == s->seg_u;
    if (same_input) { /* the segment goes on */
        if (s->mode == FR_STUCK) { /* held by a constant force within fs: no event, nothing moves */
            rest(s, t_end);
            return FR_OK;
        }
        if (s->phi_h.t != h) fr_modal_phi(s->alpha, 0.0, h, &s->phi_h);
        if (propagate(s, p, t_start, h)) return FR_OK;
    }
    MassCtx c = {s, p, NAN, {0.0, 0.0, 0.0, 0.0, 0}};
    if (!same_input) { /* input (or parameters) changed: new segment, re-decide at rest */
        if (s->n_prop > 0) evaluate(s, p, &c, t_start, t_start - s->seg_t); /* the new origin: from the old one */
        s->t = t_start;
        if (!frictionless(p) && (s->mode == FR_STUCK || s->v == 0.0)) {
            s->v = 0.0;
            set_mode(s, t_start, at_rest(p, u0, du));
        }
        begin_segment(s, p, t_start, u0, du);
        if (s->mode != FR_STUCK && s->phi_h.t != h) fr_modal_phi(s->alpha, 0.0, h, &s->phi_h);
    }
    /* segment time of the step's end: the step h itself when the segment began at the step's start (so the
     * cached coefficients apply), else measured from the origin */
    double tb = s->seg_t == t_start ? h : t_end - s->seg_t;
    double t = t_start;
    int status = FR_OK;
    for (int n = 0;; ++n) {
        double tau;
        c.tau = NAN;
        if (!next_event(s, p, &c, t - s->seg_t, tb, &tau)) break;
        if (n >= FR_MAX_EVENTS_PER_STEP) {
            status = FR_ERR_TOO_MANY_EVENTS;
            break;
        }
        double t_ev = s->seg_t + tau;
        t_ev = t_ev > t_end ? t_end : (t_ev < t ? t : t_ev);
        const double u_ev = s->seg_u + s->seg_du * tau;
        if (s->mode != FR_STUCK) {
            FrModalIncrement r;
            slide(s, tau, &r);
            s->x = s->seg_x + r.dy;
        }
        s->v = 0.0; /* the event state: at rest */
        s->t = t_ev;
        set_mode(s, t_ev, at_rest(p, u_ev, s->seg_du));
        begin_segment(s, p, t_ev, u_ev, s->seg_du);
        t = t_ev;
        tb = t_end - t_ev;
    }
    if (status == FR_OK)
        evaluate(s, p, &c, t_end, tb);
    else
        evaluate(s, p, &c, t, t - s->seg_t);
    if (status == FR_OK && !(isfinite(s->x) && isfinite(s->v))) status = FR_ERR_NONFINITE;
    return status;
}

/* The common step first, in a few comparisons and the propagation: the segment goes on under the same constant
 * input with the same parameters, and no event is possible (stuck under a force it holds, or propagate's
 * test). It decides as step_any does (arguments finite, h > 0; the state untouched when it hands over), so
 * the result is step_any's, bit for bit; anything else is step_any's from the start. */
int frmass_step(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h, double u0, double du) {
    const int finite = fabs(t_start) <= DBL_MAX && h > 0.0 && h <= DBL_MAX && fabs(u0) <= DBL_MAX;
    if (finite && du == 0.0 && s->seg_du == 0.0 && u0 == s->seg_u && (p == &s->par || same_params(&s->par, p))) {
        if (s->mode == FR_STUCK) { /* held by a constant force within fs: no event, nothing moves */
            rest(s, t_start + h);
            s->kinematics_only = 1;
            return FR_OK;
        }
        if (s->phi_h.t != h) fr_modal_phi(s->alpha, 0.0, h, &s->phi_h);
        if (propagate(s, p, t_start, h)) {
            s->kinematics_only = 1;
            return FR_OK;
        }
        const int st = slide_without_event(s, p, t_start, h);
        if (st >= 0) return st;
    }
    return step_any(s, p, t_start, h, u0, du);
}
