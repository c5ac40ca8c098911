/* FloatingOscillator: Kim & Singh (2005) Eq. 1-8 with stick/slip friction on mass 1, exact stepping
 * (see floating_oscillator.h). */
#include "floating_oscillator.h"

#include <float.h>
#include <math.h>

#include "fr_compiler.h"
#include "fr_events.h"
#include "fr_expm.h"
#include "fr_modal.h"
#include "fr_modal_inline.h"
#include "fr_params.h"

typedef struct {
    double x1, v1, x2, v2, a1, a2;
    double hold, dhold; /* holding force on mass 1 and its rate (stuck phase) */
    FrModalIncrement r; /* the active mode's increments from the origin (q sliding, eta stuck) */
} Point;

/* What one call needs: the parameters, the constants derived from them, and the current segment's constants. */
typedef struct {
    const FloatingOscillatorState *s;
    const FloatingOscillatorParams *p;
    const FoscConstants *d;
    const FoscSegment *g; /* the segment's constants */
    int frictionless;
    double tau; /* the last point evaluated (NaN: none) */
    Point pt;
} Osc;

/* The slip phase with viscous friction on mass 1 (b1 > 0), Kim & Singh (2005) Eq. 1 as one linear system
 * w' = A w of FOSC_NW states (floating_oscillator.h):
 *   x1' = v1,  m1 v1' = F1 - b1 v1 + k (x2 - x1) + c (v2 - v1),  x2' = v2,  m2 v2' = G - k (x2 - x1) - c (v2 - v1),
 *   F1' = F1'(0) (constant slope), G' = 0,
 * positions as increments from the origin (the spring's stretch there is in F1 and G). */
static void slip_matrix(const FloatingOscillatorParams *p, double *A) {
    for (int i = 0; i < FOSC_NW * FOSC_NW; ++i) A[i] = 0.0;
    const double i1 = 1.0 / p->m1, i2 = 1.0 / p->m2;
    A[0 * FOSC_NW + 1] = 1.0;
    A[1 * FOSC_NW + 0] = -p->k * i1;
    A[1 * FOSC_NW + 1] = -(p->b1 + p->c) * i1;
    A[1 * FOSC_NW + 2] = p->k * i1;
    A[1 * FOSC_NW + 3] = p->c * i1;
    A[1 * FOSC_NW + 4] = i1;
    A[2 * FOSC_NW + 3] = 1.0;
    A[3 * FOSC_NW + 0] = p->k * i2;
    A[3 * FOSC_NW + 1] = p->c * i2;
    A[3 * FOSC_NW + 2] = -p->k * i2;
    A[3 * FOSC_NW + 3] = -p->c * i2;
    A[3 * FOSC_NW + 6] = i2;
    A[4 * FOSC_NW + 5] = 1.0;
}

/* Constants derived from the parameters, Kim & Singh (2005) Eq. 8: M = m1 + m2, omega^2 = k M/(m1 m2);
 * derived again only when a parameter they depend on changed (then the cached coefficients go too).
 * Returns 1 if they were derived. */
static int same_params(const FoscConstants *d, const FloatingOscillatorParams *p) {
    const FloatingOscillatorParams *q = &d->par;
    return (q->m1 == p->m1) & (q->m2 == p->m2) & (q->k == p->k) & (q->c == p->c) & (q->fc == p->fc) &
           (q->fs == p->fs) & (q->b1 == p->b1);
}

static int derive_constants(FoscConstants *d, const FloatingOscillatorParams *p) {
    if (same_params(d, p)) return 0;
    d->par = *p;
    const double M = p->m1 + p->m2;
    d->inv_M = 1.0 / M;
    d->inv_m1 = 1.0 / p->m1;
    d->inv_m2 = 1.0 / p->m2;
    d->rho = p->m2 / p->m1;
    const double inv_mu = M * d->inv_m1 * d->inv_m2;
    d->alpha_q = p->c * inv_mu;
    d->kappa_q = p->k * inv_mu;
    d->alpha_s = p->c * d->inv_m2;
    d->kappa_s = p->k * d->inv_m2;
    d->dt_q = fr_modal_sample_interval(d->kappa_q);
    d->dt_s = fr_modal_sample_interval(d->kappa_s);
    d->inv_omega_q = d->kappa_q > 0.0 ? 1.0 / sqrt(d->kappa_q) : INFINITY;
    d->inv_omega_s = d->kappa_s > 0.0 ? 1.0 / sqrt(d->kappa_s) : INFINITY;
    d->phi_q.alpha = d->alpha_q; /* the modes, for mode_increment; no coefficients yet */
    d->phi_q.kappa = d->kappa_q;
    d->phi_s.alpha = d->alpha_s;
    d->phi_s.kappa = d->kappa_s;
    d->phi_q.t = d->phi_s.t = NAN;
    d->E_t = NAN;
    d->dt_w = d->dt_q;
    if (p->b1 > 0.0) {
        slip_matrix(p, d->A_w);
        /* besides the flexible mode (whose damped frequency stays below omega), the decay rates: their sum
         * is the trace (b1 + c)/m1 + c/m2; sample at 1/8 of the shortest time constant as well */
        const double rate = (p->b1 + p->c) * d->inv_m1 + p->c * d->inv_m2;
        d->dt_w = fmin(d->dt_q, 0.125 / rate);
    }
    /* each sample of the viscous slip phase is a matrix exponential (~100x a modal one): a smaller budget */
    const double max_samples = p->b1 > 0.0 ? FOSC_MAX_SAMPLES_PER_STEP_VISCOUS : FR_MAX_SAMPLES_PER_STEP;
    d->h_max = max_samples * fmin(d->dt_w, d->dt_s);
    return 1;
}

/* The closed-form coefficients of the active phase's mode over one step h, computed unless cached. */
static ALWAYS_INLINE void cache_step_phi(FloatingOscillatorState *s, double h) {
    FoscConstants *d = &s->consts;
    if (s->mode == FR_STUCK) {
        if (d->phi_s.t != h) fr_modal_phi(d->alpha_s, d->kappa_s, h, &d->phi_s);
    } else if (d->par.b1 > 0.0) {
        if (d->E_t != h) d->E_t = fr_expm(FOSC_NW, d->A_w, h, d->E_w) == 0 ? h : NAN;
    } else {
        if (d->phi_q.t != h) fr_modal_phi(d->alpha_q, d->kappa_q, h, &d->phi_q);
    }
}

/* What one call works with: the state, the parameters, the derived and the segment's constants. */
static void osc_bind(Osc *c, const FloatingOscillatorState *s, const FloatingOscillatorParams *p) {
    c->s = s;
    c->p = p;
    c->d = &s->consts;
    c->g = &s->seg_c;
    c->frictionless = !(p->fs > 0.0);
    c->tau = NAN;
}

/* Coulomb friction on mass 1 while sliding, Kim & Singh (2005) Eq. 3: fc sgn(v1) (0 if frictionless). */
static double friction_sliding(const FloatingOscillatorState *s, const FloatingOscillatorParams *p) {
    return !(p->fs > 0.0) ? 0.0 : fr_coulomb(s->mode, p->fc);
}

/* The segment's constants (after the origin, the mode or the parameters changed). */
static void segment_constants(FloatingOscillatorState *s, const FloatingOscillatorParams *p) {
    const FoscConstants *d = &s->consts;
    FoscSegment *g = &s->seg_c;
    g->e0 = s->seg_x2 - s->seg_x1;
    g->P1 = s->seg_du;
    if (s->mode == FR_STUCK) {
        g->fric = 0.0;
        g->P0 = 0.0;
        g->dtheta0 = 0.0;
        g->de0 = s->seg_v2;
        g->a0 = -(d->alpha_s * g->de0 + d->kappa_s * g->e0); /* eta'' */
        g->y1_0 = g->de0;
    } else {
        g->fric = friction_sliding(s, p);
        g->P0 = s->seg_u - g->fric;
        g->dtheta0 = (p->m1 * s->seg_v1 + p->m2 * s->seg_v2) * d->inv_M;
        g->de0 = s->seg_v2 - s->seg_v1;
        const double q0 = p->m1 * g->e0 * d->inv_M, dq0 = p->m1 * g->de0 * d->inv_M;
        g->a0 = -g->P0 * d->inv_M - d->alpha_q * dq0 - d->kappa_q * q0; /* q'' */
        g->y1_0 = dq0;
    }
}

/* Holding force on mass 1 at rest, Kim & Singh (2005) Eq. 4 with the damper: u + k (x2 - x1) + c x2'. */
static double holding_force(const FloatingOscillatorParams *p, double u, double x1, double x2, double v2) {
    return u + p->k * (x2 - x1) + p->c * v2;
}

/* Round-off band of the stick/slip decision: FR_TOL_REL times the forces in Eq. 4. */
static double band(const FloatingOscillatorParams *p, double u, double x1, double x2, double v2) {
    return FR_TOL_REL * (p->fs + fabs(u) + fabs(p->k * (x2 - x1)) + fabs(p->c * v2));
}

/* The active mode from the origin over tau, with the cached coefficients when tau is the step h. */
static void mode_increment(const FrModalPhi *phi, double v0, double a0, double f1, double tau, FrModalIncrement *r) {
    if (tau == phi->t)
        fr_modal_apply_inline(phi, v0, a0, f1, r);
    else
        fr_modal_increment(phi->alpha, phi->kappa, v0, a0, f1, tau, r);
}

/* Slip phase at segment time tau from the flexible mode's increments o->r, Kim & Singh (2005) Eq. 7-8 with
 * the damper: rigid mode theta'' = P/M and flexible mode q'' + (c/mu) q' + (k/mu) q = -P/M,
 * P = u0 + du t - fc sgn(v1), mu = m1 m2/M; x1 = theta - (m2/m1) q, x2 = theta + q, all as increments from
 * the origin. */
static ALWAYS_INLINE void slip_point(const Osc *c, double tau, Point *o) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    const FoscConstants *d = c->d;
    const FrModalIncrement *r = &o->r;
    const double r_theta = 0.5 * c->g->P1 * d->inv_M * tau * tau; /* theta' - theta'0 - tau theta''0 */
    const double d_theta = tau * (c->g->dtheta0 + tau * (0.5 * c->g->P0 + c->g->P1 * tau * (1.0 / 6.0)) * d->inv_M);
    const double dd_theta = tau * c->g->P0 * d->inv_M + r_theta; /* theta' - theta'0 */
    o->x1 = s->seg_x1 + d_theta - d->rho * r->dy;
    o->x2 = s->seg_x2 + d_theta + r->dy;
    o->v1 = r->small ? s->seg_v1 + (tau * s->seg_a1 + (r_theta - d->rho * r->rv))
                     : s->seg_v1 + (dd_theta - d->rho * r->dv);
    o->v2 = s->seg_v2 + dd_theta + r->dv;
    const double e = c->g->e0 + (1.0 + d->rho) * r->dy, de = c->g->de0 + (1.0 + d->rho) * r->dv;
    const double spring = p->k * e + p->c * de;
    const double u = s->seg_u + c->g->P1 * tau;
    o->a1 = (u - c->g->fric + spring) * d->inv_m1;
    o->a2 = -spring * d->inv_m2;
    o->hold = u + spring;
    o->dhold = c->g->P1 + p->k * de + p->c * (1.0 + d->rho) * r->a;
}

/* Slip phase with viscous friction on mass 1 (b1 > 0) at segment time tau: w(tau) = exp(tau A) w(0)
 * (slip_matrix), with the step's cached exponential when tau is the step. */
static void slip_viscous(const Osc *c, double tau, Point *o) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    const FoscConstants *d = c->d;
    const double ke0 = p->k * c->g->e0;
    const double w0[FOSC_NW] = {0.0, s->seg_v1, 0.0, s->seg_v2, c->g->P0 + ke0, c->g->P1, -ke0};
    double Et[FOSC_NW * FOSC_NW];
    const double *E = d->E_w;
    if (tau != d->E_t) {
        if (fr_expm(FOSC_NW, d->A_w, tau, Et) != 0)
            for (int i = 0; i < FOSC_NW * FOSC_NW; ++i) Et[i] = NAN;
        E = Et;
    }
    double w[4];
    for (int i = 0; i < 4; ++i) {
        double acc = 0.0;
        for (int j = 0; j < FOSC_NW; ++j) acc += E[i * FOSC_NW + j] * w0[j];
        w[i] = acc;
    }
    o->r.dy = o->r.dv = o->r.rv = o->r.a = 0.0; /* no modal increments: this phase is not propagated */
    o->r.small = 0;
    o->x1 = s->seg_x1 + w[0];
    o->v1 = w[1];
    o->x2 = s->seg_x2 + w[2];
    o->v2 = w[3];
    const double e = c->g->e0 + (w[2] - w[0]), de = w[3] - w[1];
    const double spring = p->k * e + p->c * de;
    const double u = s->seg_u + c->g->P1 * tau;
    o->a1 = (u - c->g->fric - p->b1 * o->v1 + spring) * d->inv_m1;
    o->a2 = -spring * d->inv_m2;
    o->hold = u + spring;
    o->dhold = c->g->P1 + p->k * de + p->c * (o->a2 - o->a1);
}

/* Slip phase from the segment origin (Kim & Singh 2005, Eq. 7-8), see slip_point; with b1 > 0, slip_viscous. */
static void slip(const Osc *c, double tau, Point *o) {
    if (c->d->par.b1 > 0.0) {
        slip_viscous(c, tau, o);
        return;
    }
    mode_increment(&c->d->phi_q, c->g->y1_0, c->g->a0, -c->g->P1 * c->d->inv_M, tau, &o->r);
    slip_point(c, tau, o);
}

/* Stuck phase at segment time tau from the increments o->r of eta, Kim & Singh (2005) Eq. 55 with the
 * damper: x1 held, m2 eta'' + c eta' + k eta = 0, hold = u + k eta + c eta' (Eq. 4). */
static ALWAYS_INLINE void stuck_point(const Osc *c, double tau, Point *o) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    const FrModalIncrement *r = &o->r;
    o->x1 = s->seg_x1;
    o->v1 = 0.0;
    o->a1 = 0.0;
    o->x2 = s->seg_x2 + r->dy;
    o->v2 = s->seg_v2 + r->dv;
    o->a2 = r->a;
    o->hold = s->seg_hold + c->g->P1 * tau + p->k * r->dy + p->c * r->dv;
    o->dhold = c->g->P1 + p->k * o->v2 + p->c * o->a2;
}

/* Stuck phase from the segment origin (Kim & Singh 2005, Eq. 55), see stuck_point. */
static void stuck(const Osc *c, double tau, Point *o) {
    mode_increment(&c->d->phi_s, c->g->de0, c->g->a0, 0.0, tau, &o->r);
    stuck_point(c, tau, o);
}

/* State at segment time tau in the current phase (slip: Eq. 7-8; stuck: Eq. 55). */
static void point(const Osc *c, double tau, Point *o) {
    if (c->s->mode == FR_STUCK)
        stuck(c, tau, o);
    else
        slip(c, tau, o);
}

/* Slip -> rest: sgn(v1) v1 falls below zero. Stuck -> slip: fs + tol -/+ hold falls below zero. */
static ALWAYS_INLINE void indicators_at(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, const Point *o,
                          double *g, double *dg) {
    if (s->mode == FR_STUCK) {
        const double lim = p->fs + s->seg_tol;
        g[0] = lim - o->hold;
        dg[0] = -o->dhold;
        g[1] = lim + o->hold;
        dg[1] = o->dhold;
    } else {
        g[0] = (double)s->mode * o->v1;
        dg[0] = (double)s->mode * o->a1;
        g[1] = dg[1] = 0.0;
    }
}

/* The event indicators at tau, caching the point evaluated (for fr_first_event). */
static void indicators(void *ctx, double tau, double *g, double *dg) {
    Osc *c = ctx;
    point(c, tau, &c->pt);
    c->tau = tau;
    indicators_at(c->s, c->p, &c->pt, g, dg);
}

/* Mode of mass 1 at rest (Kim & Singh 2005, Eq. 3-4): hold = u + k eta + c eta', and its rate while held. */
static FrictionMode at_rest(const FloatingOscillatorParams *p, double u, double du, double x1, double x2,
                            double v2) {
    const double e = x2 - x1;
    const double hold = holding_force(p, u, x1, x2, v2);
    const double a2 = -(p->k * e + p->c * v2) / p->m2;
    const double dhold = du + p->k * v2 + p->c * a2;
    return fr_mode_at_rest(hold, dhold, p->fs, band(p, u, x1, x2, v2));
}

/* Mode change at time t: count it and report it (old -> new) to the callback. */
static void set_mode(FloatingOscillatorState *s, double t, FrictionMode m) {
    if (m == s->mode) return;
    const FrictionMode old = s->mode;
    s->mode = m;
    s->events += 1;
    s->t_last_event = t;
    if (s->on_event != NULL) s->on_event(s->event_ctx, t, (int)old, (int)m);
}

/* New segment origin at time t: the current physical state and mode, input u0 + du (t' - t). */
static void begin_segment(FloatingOscillatorState *s, Osc *c, double t, double u0, double du) {
    const FloatingOscillatorParams *p = c->p;
    if (s->mode == FR_STUCK) s->v1 = 0.0;
    s->seg_t = t;
    s->seg_x1 = s->x1;
    s->seg_v1 = s->v1;
    s->seg_x2 = s->x2;
    s->seg_v2 = s->v2;
    s->seg_u = u0;
    s->seg_du = du;
    s->seg_hold = holding_force(p, u0, s->x1, s->x2, s->v2);
    s->seg_tol = band(p, u0, s->x1, s->x2, s->v2);
    double a1 = (u0 - friction_sliding(s, p) - p->b1 * s->v1 + p->k * (s->x2 - s->x1) + p->c * (s->v2 - s->v1)) *
                c->d->inv_m1;
    if (s->mode == FR_STUCK)
        a1 = 0.0;
    else if (!c->frictionless && s->v1 == 0.0 && (double)s->mode * a1 < 0.0)
        a1 = 0.0; /* sliding off from rest with a net force inside the round-off band: zero acceleration */
    s->seg_a1 = a1;
    segment_constants(s, p);
    c->tau = NAN;
    Point o; /* the indicators at the origin, for the first scan */
    point(c, 0.0, &o);
    s->ind_tau = 0.0;
    indicators_at(s, p, &o, s->ind_g, s->ind_dg);
}

/* Next event in (ta, tb] of segment time, sampled at 1/8 of the period of the active mode. */
static int next_event(const FloatingOscillatorState *s, Osc *c, double ta, double tb, double *tau) {
    if (c->frictionless || !(tb > ta)) return 0;
    const int stuck_phase = s->mode == FR_STUCK;
    const int cached = s->ind_tau == ta;
    int which;
    const double dt = stuck_phase ? c->d->dt_s : c->d->dt_w;
    return fr_first_event(indicators, c, stuck_phase ? 2 : 1, ta, tb, dt,
                          2.0 * DBL_EPSILON * fabs(s->seg_t), cached ? s->ind_g : NULL,
                          cached ? s->ind_dg : NULL, tau, &which);
}

/* The outputs at time t, segment time tau, from the point o. */
static ALWAYS_INLINE void publish(FloatingOscillatorState *s, const Osc *c, const Point *o, double t, double tau) {
    const FloatingOscillatorParams *p = c->p;
    const FoscConstants *d = c->d;
    s->t = t;
    s->u = s->seg_u + s->seg_du * tau;
    s->x1 = o->x1;
    s->v1 = o->v1;
    s->x2 = o->x2;
    s->v2 = o->v2;
    s->a1 = o->a1;
    s->a2 = o->a2;
    s->f = s->mode == FR_STUCK ? o->hold : c->g->fric;
    s->theta = (p->m1 * o->x1 + p->m2 * o->x2) * d->inv_M;
    s->dtheta = (p->m1 * o->v1 + p->m2 * o->v2) * d->inv_M;
    s->q = p->m1 * (o->x2 - o->x1) * d->inv_M;
    s->dq = p->m1 * (o->v2 - o->v1) * d->inv_M;
}

/* Outputs at time t, segment time tau, of the current segment (from the last evaluated point if that is
 * where it was), and the active mode's increments there, from which the next steps may propagate. */
static void evaluate(FloatingOscillatorState *s, const Osc *c, double t, double tau) {
    const FrModalPhi *phi = s->mode == FR_STUCK ? &c->d->phi_s : &c->d->phi_q;
    const double f1 = s->mode == FR_STUCK ? 0.0 : -c->g->P1 * c->d->inv_M;
    Point o;
    if (c->tau == tau)
        o = c->pt;
    else
        point(c, tau, &o);
    s->ind_tau = tau; /* the indicators there, for the next step */
    indicators_at(s, c->p, &o, s->ind_g, s->ind_dg);
    s->seg_dy = o.r.dy;
    s->seg_dv = o.r.dv;
    s->seg_rv = o.r.rv;
    s->seg_da = f1 * tau - phi->alpha * o.r.dv - phi->kappa * o.r.dy; /* y'' - y''0 without cancellation */
    s->seg_a = o.r.a;
    s->n_prop = 0;
    publish(s, c, &o, t, tau);
}

/* One step h of a segment under the same constant input, propagated from the step's start with the cached
 * coefficients instead of from the origin. The active mode (q sliding, eta stuck) goes from its rate and
 * acceleration at the step's start, and its increments from the origin are summed; the rigid mode (a
 * polynomial) is still evaluated from the origin. Exact in exact arithmetic, since the closed form composes
 * (e^((tau + h)A) = e^(hA) e^(tau A)); in floating point each step adds a few ulps, so at most
 * FR_MODAL_REANCHOR steps in a row are propagated and the next is evaluated from the origin again.
 * Returns 0 (state untouched) when the step might hold an event: then it is taken from the origin with the
 * event search. With h within the sampling interval, fr_first_event would scan the step as one sub-interval
 * and find no event when every indicator is >= 0 at both ends without turning from falling to rising; that
 * test is made here, each indicator kept FR_MODAL_PROP_ULPS ulps clear of zero (of the terms it sums, the
 * mode's oscillation amplitude included), which covers what the propagation can differ from the origin's
 * closed form. */
static ALWAYS_INLINE int propagate(FloatingOscillatorState *s, const Osc *c, double t_start, double h) {
    const FoscConstants *d = c->d;
    const int stuck_phase = s->mode == FR_STUCK;
    if (!stuck_phase && d->par.b1 > 0.0) return 0; /* the viscous slip phase is evaluated from its origin */
    if (s->n_prop >= FR_MODAL_REANCHOR || !(fabs(t_start - s->t) <= 4.0 * DBL_EPSILON * fabs(t_start)) ||
        (!c->frictionless && !(h <= (stuck_phase ? d->dt_s : d->dt_q))))
        return 0;
    const FrModalPhi *phi = stuck_phase ? &d->phi_s : &d->phi_q;
    const double tau = (t_start + h) - s->seg_t;
    FrModalIncrement rh; /* the active mode over h from its state at the step's start, input constant */
    fr_modal_apply_inline(phi, c->g->y1_0 + s->seg_dv, s->seg_a, 0.0, &rh);
    Point o;
    o.r.dy = s->seg_dy + rh.dy;
    o.r.dv = s->seg_dv + rh.dv;
    o.r.rv = s->seg_rv + (rh.rv + h * s->seg_da); /* y' - y'0 - tau y''0, summed without cancellation */
    o.r.a = rh.a;
    o.r.small = fr_modal_small_inline(phi->alpha, phi->kappa, tau);
    const double da = s->seg_da - phi->alpha * rh.dv - phi->kappa * rh.dy;
    double g[FR_MAX_INDICATORS], dg[FR_MAX_INDICATORS];
    if (stuck_phase)
        stuck_point(c, tau, &o);
    else
        slip_point(c, tau, &o);
    indicators_at(s, c->p, &o, g, dg);
    if (!c->frictionless) {
        /* round-off scale of the indicators: the terms they sum, the mode's swing over the steps since the
         * origin's evaluation (|y'| bounded by its rate and acceleration over T = min(1/omega,
         * FR_MODAL_REANCHOR h)), and their rates times the step's end time (the rounding of the time grid) */
        const FloatingOscillatorParams *p = c->p;
        const double T_mode = stuck_phase ? d->inv_omega_s : d->inv_omega_q, T_steps = FR_MODAL_REANCHOR * h;
        const double T = T_mode < T_steps ? T_mode : T_steps; /* fmin of two numbers > 0 (no libm call) */
        const double swing = fabs(c->g->y1_0) + fabs(o.r.dv) + fabs(o.r.a) * T;
        const double grid = (fabs(s->ind_dg[0]) + fabs(dg[0])) * fabs(t_start + h);
        const double scale = stuck_phase ? p->fs + fabs(s->seg_hold) + p->k * (fabs(o.r.dy) + swing * T) +
                                               p->c * (fabs(o.r.dv) + swing) + grid
                                         : fabs(s->seg_v1) + fabs(tau * c->g->P0 * d->inv_M) +
                                               d->rho * (fabs(o.r.dv) + swing) + grid;
        const double margin = FR_MODAL_PROP_ULPS * DBL_EPSILON * scale;
        for (int i = 0; i < (stuck_phase ? 2 : 1); ++i)
            if (!(s->ind_g[i] > margin && g[i] > margin) || (s->ind_dg[i] < 0.0 && dg[i] > 0.0)) return 0;
    }
    s->seg_dy = o.r.dy;
    s->seg_dv = o.r.dv;
    s->seg_rv = o.r.rv;
    s->seg_da = da;
    s->seg_a = o.r.a;
    s->ind_tau = NAN; /* propagated indicators: the next step from the origin evaluates them afresh */
    for (int i = 0; i < FR_MAX_INDICATORS; ++i) {
        s->ind_g[i] = g[i];
        s->ind_dg[i] = dg[i];
    }
    s->n_prop += 1;
    publish(s, c, &o, t_start + h, tau);
    return 1;
}

/* Parameter ranges of Kim & Singh (2005) Eq. 1-3: m1, m2 > 0; k, c, fc, b1 >= 0; fs >= fc. */
int fosc_check_params(const FloatingOscillatorParams *p, char *msg, size_t msg_len) {
    if (fr_check_lower_bound("m1", p->m1, 0.0, NULL, 1, "kg", msg, msg_len)) return 1;
    if (fr_check_lower_bound("m2", p->m2, 0.0, NULL, 1, "kg", msg, msg_len)) return 1;
    if (fr_check_lower_bound("k", p->k, 0.0, NULL, 0, "N/m", msg, msg_len)) return 1;
    if (fr_check_lower_bound("c", p->c, 0.0, NULL, 0, "N s/m", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fc", p->fc, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, p->fc, "fc", 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("b1", p->b1, 0.0, NULL, 0, "N s/m", msg, msg_len)) return 1;
    return fr_params_ok(msg, msg_len);
}

/* Initial mode from v1 and, at rest, from the holding force (Kim & Singh 2005, Eq. 3-4). */
void fosc_init(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t0, double x1, double v1,
               double x2, double v2, double u0) {
    s->t = t0;
    s->x1 = x1;
    s->v1 = v1;
    s->x2 = x2;
    s->v2 = v2;
    s->events = 0;
    s->t_last_event = NAN;
    s->on_event = NULL;
    s->event_ctx = NULL;
    if (!(p->fs > 0.0)) /* frictionless: no events, the mode is fixed */
        s->mode = (v1 < 0.0 || (v1 == 0.0 && u0 < 0.0)) ? FR_SLIDING_BACKWARD : FR_SLIDING_FORWARD;
    else if (v1 > 0.0)
        s->mode = FR_SLIDING_FORWARD;
    else if (v1 < 0.0)
        s->mode = FR_SLIDING_BACKWARD;
    else { /* at rest: stuck, or a breakaway at t0 counted as the event it is (as when u0 arrives at t0 later) */
        s->mode = FR_STUCK;
        set_mode(s, t0, at_rest(p, u0, 0.0, x1, x2, v2));
    }
    s->consts.par.m1 = NAN;
    s->kinematics_only = 0;
    derive_constants(&s->consts, p);
    Osc c;
    osc_bind(&c, s, p);
    begin_segment(s, &c, t0, u0, 0.0);
    evaluate(s, &c, t0, 0.0);
}

/* One communication step of Kim & Singh (2005) Eq. 1 under an affine input, through all events: every case,
 * with the checks of the arguments (fosc_step tries the common one first). */
static NOINLINE int step_any(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t_start, double h,
                             double u0, double du) {
    if (!isfinite(t_start) || !isfinite(h) || !(h > 0.0) || !isfinite(u0) || !isfinite(du)) return FR_ERR_INPUT;
    s->kinematics_only = 0;
    const int new_params = derive_constants(&s->consts, p); /* (not in FMI) they take effect from t_start */
    if (new_params) s->n_prop = 0;                            /* the state as it is: the new segment's origin */
    const double t_end = t_start + h;
    Osc c;
    osc_bind(&c, s, p);
    if (!c.frictionless && !(h <= s->consts.h_max)) return FR_ERR_STEP_TOO_LONG;
    const int same_input = !new_params && du == 0.0 && s->seg_du == 0.0 && u0 == s->seg_u;
    if (same_input) { /* the segment goes on */
        cache_step_phi(s, h);
        if (propagate(s, &c, t_start, h)) return FR_OK;
    } else { /* input (or parameters) changed: new segment, re-decide at rest */
        if (s->n_prop > 0) evaluate(s, &c, t_start, t_start - s->seg_t); /* the new origin: from the old one */
        s->t = t_start;
        if (!c.frictionless && (s->mode == FR_STUCK || s->v1 == 0.0)) {
            s->v1 = 0.0;
            set_mode(s, t_start, at_rest(p, u0, du, s->x1, s->x2, s->v2));
        }
        begin_segment(s, &c, t_start, u0, du);
    }
    cache_step_phi(s, h);
    /* segment time of the step's end: the step h itself when the segment began at the step's start (so the
     * cached coefficients apply), else measured from the origin */
    double tb = s->seg_t == t_start ? h : t_end - s->seg_t;
    double t = t_start;
    int status = FR_OK;
    for (int n = 0;; ++n) {
        double tau;
        if (!next_event(s, &c, t - s->seg_t, tb, &tau)) break;
        if (n >= FR_MAX_EVENTS_PER_STEP) {
            status = FR_ERR_TOO_MANY_EVENTS;
            break;
        }
        double t_ev = s->seg_t + tau;
        t_ev = t_ev > t_end ? t_end : (t_ev < t ? t : t_ev);
        const double u_ev = s->seg_u + s->seg_du * tau;
        Point o;
        point(&c, tau, &o);
        s->x1 = o.x1;
        s->x2 = o.x2;
        s->v2 = o.v2;
        s->v1 = 0.0; /* the event state: mass 1 at rest */
        s->t = t_ev;
        set_mode(s, t_ev, at_rest(p, u_ev, s->seg_du, s->x1, s->x2, s->v2));
        begin_segment(s, &c, t_ev, u_ev, s->seg_du);
        t = t_ev;
        tb = t_end - t_ev;
    }
    if (status == FR_OK)
        evaluate(s, &c, t_end, tb);
    else
        evaluate(s, &c, t, t - s->seg_t);
    if (status == FR_OK && !(isfinite(s->x1) && isfinite(s->v1) && isfinite(s->x2) && isfinite(s->v2)))
        status = FR_ERR_NONFINITE;
    return status;
}

/* The common step first: the segment goes on under the same constant input with the same parameters, and no
 * event is possible (propagate's test). It decides as step_any does (arguments finite, h > 0, the step not too
 * long; the state untouched when it hands over), so the result is step_any's, bit for bit; anything else is
 * step_any's from the start. */
int fosc_step(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t_start, double h, double u0,
              double du) {
    const int finite = fabs(t_start) <= DBL_MAX && h > 0.0 && h <= DBL_MAX && fabs(u0) <= DBL_MAX;
    if (finite && du == 0.0 && s->seg_du == 0.0 && u0 == s->seg_u &&
        (p == &s->consts.par || same_params(&s->consts, p))) {
        Osc c;
        osc_bind(&c, s, p);
        if (!c.frictionless && !(h <= s->consts.h_max)) return FR_ERR_STEP_TOO_LONG;
        cache_step_phi(s, h);
        if (propagate(s, &c, t_start, h)) {
            s->kinematics_only = 1;
            return FR_OK;
        }
    }
    return step_any(s, p, t_start, h, u0, du);
}
