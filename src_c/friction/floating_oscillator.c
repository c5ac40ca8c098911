/* FloatingOscillator: Kim & Singh (2005) Eq. 1-8 with stick/slip friction on mass 1, exact stepping
 * (see floating_oscillator.h). */
#include "floating_oscillator.h"

#include <float.h>
#include <math.h>

#include "fr_events.h"
#include "fr_modal.h"
#include "fr_params.h"

typedef struct {
    double x1, v1, x2, v2, a1, a2;
    double hold, dhold; /* holding force on mass 1 and its rate (stuck phase) */
} Point;

/* What one call needs: the parameters, constants derived from them, and the current segment's constants. */
typedef struct {
    const FloatingOscillatorState *s;
    const FloatingOscillatorParams *p;
    int frictionless;
    double inv_M, inv_m1, inv_m2, rho; /* 1/(m1 + m2), 1/m1, 1/m2, m2/m1 */
    double alpha_q, kappa_q;           /* flexible mode of the slip phase: c/mu, k/mu, mu = m1 m2/M (Eq. 8) */
    double alpha_s, kappa_s;           /* mass 2 about the stuck mass 1: c/m2, k/m2 (Eq. 55) */
    /* segment constants */
    double fric;                  /* friction while sliding: fc sgn(v1) */
    double P0, P1;                /* net force on the rigid mode at the origin, u0 - fric, and its slope du */
    double dtheta0, e0, de0, a0;  /* theta', eta = x2 - x1, eta' and the modal acceleration at the origin */
    double tau;                   /* the last point evaluated (NaN: none) */
    Point pt;
} Osc;

/* Constants derived from the parameters, Kim & Singh (2005) Eq. 8: M = m1 + m2, omega^2 = k M/(m1 m2). */
static void osc_constants(Osc *c, const FloatingOscillatorState *s, const FloatingOscillatorParams *p) {
    c->s = s;
    c->p = p;
    c->frictionless = !(p->fs > 0.0);
    const double M = p->m1 + p->m2;
    c->inv_M = 1.0 / M;
    c->inv_m1 = 1.0 / p->m1;
    c->inv_m2 = 1.0 / p->m2;
    c->rho = p->m2 / p->m1;
    const double inv_mu = M * c->inv_m1 * c->inv_m2;
    c->alpha_q = p->c * inv_mu;
    c->kappa_q = p->k * inv_mu;
    c->alpha_s = p->c * c->inv_m2;
    c->kappa_s = p->k * c->inv_m2;
    c->tau = NAN;
}

/* Coulomb friction on mass 1 while sliding, Kim & Singh (2005) Eq. 3: fc sgn(v1) (0 if frictionless). */
static double friction_sliding(const FloatingOscillatorState *s, const Osc *c) {
    return c->frictionless ? 0.0 : fr_coulomb(s->mode, c->p->fc);
}

/* The segment's constants (after the origin or the mode changed). */
static void segment_constants(Osc *c) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    c->e0 = s->seg_x2 - s->seg_x1;
    c->P1 = s->seg_du;
    c->tau = NAN;
    if (s->mode == FR_STUCK) {
        c->fric = 0.0;
        c->P0 = 0.0;
        c->dtheta0 = 0.0;
        c->de0 = s->seg_v2;
        c->a0 = -(c->alpha_s * c->de0 + c->kappa_s * c->e0); /* eta'' */
    } else {
        c->fric = friction_sliding(s, c);
        c->P0 = s->seg_u - c->fric;
        c->dtheta0 = (p->m1 * s->seg_v1 + p->m2 * s->seg_v2) * c->inv_M;
        c->de0 = s->seg_v2 - s->seg_v1;
        const double q0 = p->m1 * c->e0 * c->inv_M, dq0 = p->m1 * c->de0 * c->inv_M;
        c->a0 = -c->P0 * c->inv_M - c->alpha_q * dq0 - c->kappa_q * q0; /* q'' */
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

/* Slip phase from the segment origin, Kim & Singh (2005) Eq. 7-8 with the damper: rigid mode
 * theta'' = P/M and flexible mode q'' + (c/mu) q' + (k/mu) q = -P/M, P = u0 + du t - fc sgn(v1), mu = m1 m2/M;
 * x1 = theta - (m2/m1) q, x2 = theta + q, all as increments from the origin. */
static void slip(const Osc *c, double tau, Point *o) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    const double dq0 = p->m1 * c->de0 * c->inv_M;
    FrModalIncrement r;
    fr_modal_increment(c->alpha_q, c->kappa_q, dq0, c->a0, -c->P1 * c->inv_M, tau, &r);
    const double r_theta = 0.5 * c->P1 * c->inv_M * tau * tau; /* theta' - theta'0 - tau theta''0 */
    const double d_theta = tau * (c->dtheta0 + tau * (0.5 * c->P0 + c->P1 * tau * (1.0 / 6.0)) * c->inv_M);
    const double dd_theta = tau * c->P0 * c->inv_M + r_theta; /* theta' - theta'0 */
    o->x1 = s->seg_x1 + d_theta - c->rho * r.dy;
    o->x2 = s->seg_x2 + d_theta + r.dy;
    o->v1 = r.small ? s->seg_v1 + (tau * s->seg_a1 + (r_theta - c->rho * r.rv))
                    : s->seg_v1 + (dd_theta - c->rho * r.dv);
    o->v2 = s->seg_v2 + dd_theta + r.dv;
    const double e = c->e0 + (1.0 + c->rho) * r.dy, de = c->de0 + (1.0 + c->rho) * r.dv;
    const double spring = p->k * e + p->c * de;
    const double u = s->seg_u + c->P1 * tau;
    o->a1 = (u - c->fric + spring) * c->inv_m1;
    o->a2 = -spring * c->inv_m2;
    o->hold = u + spring;
    o->dhold = c->P1 + p->k * de + p->c * (1.0 + c->rho) * r.a;
}

/* Stuck phase from the segment origin, Kim & Singh (2005) Eq. 55 with the damper: x1 held,
 * m2 eta'' + c eta' + k eta = 0, hold = u + k eta + c eta' (Eq. 4). */
static void stuck(const Osc *c, double tau, Point *o) {
    const FloatingOscillatorState *s = c->s;
    const FloatingOscillatorParams *p = c->p;
    FrModalIncrement r;
    fr_modal_increment(c->alpha_s, c->kappa_s, c->de0, c->a0, 0.0, tau, &r);
    o->x1 = s->seg_x1;
    o->v1 = 0.0;
    o->a1 = 0.0;
    o->x2 = s->seg_x2 + r.dy;
    o->v2 = s->seg_v2 + r.dv;
    o->a2 = r.a;
    o->hold = s->seg_hold + c->P1 * tau + p->k * r.dy + p->c * r.dv;
    o->dhold = c->P1 + p->k * o->v2 + p->c * o->a2;
}

/* State at segment time tau in the current phase (slip: Eq. 7-8; stuck: Eq. 55). */
static void point(const Osc *c, double tau, Point *o) {
    if (c->s->mode == FR_STUCK)
        stuck(c, tau, o);
    else
        slip(c, tau, o);
}

/* Slip -> rest: sgn(v1) v1 falls below zero. Stuck -> slip: fs + tol -/+ hold falls below zero. */
static void indicators_at(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, const Point *o,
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
    double a1 = (u0 - friction_sliding(s, c) + p->k * (s->x2 - s->x1) + p->c * (s->v2 - s->v1)) * c->inv_m1;
    if (s->mode == FR_STUCK)
        a1 = 0.0;
    else if (!c->frictionless && s->v1 == 0.0 && (double)s->mode * a1 < 0.0)
        a1 = 0.0; /* sliding off from rest with a net force inside the round-off band: zero acceleration */
    s->seg_a1 = a1;
    segment_constants(c);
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
    const double dt = fr_modal_sample_interval(stuck_phase ? c->kappa_s : c->kappa_q);
    return fr_first_event(indicators, c, stuck_phase ? 2 : 1, ta, tb, dt,
                          2.0 * DBL_EPSILON * fabs(s->seg_t), cached ? s->ind_g : NULL,
                          cached ? s->ind_dg : NULL, tau, &which);
}

/* Outputs at time t of the current segment (from the last evaluated point if that is where it was). */
static void evaluate(FloatingOscillatorState *s, const Osc *c, double t) {
    const FloatingOscillatorParams *p = c->p;
    const double tau = t - s->seg_t;
    Point o;
    if (c->tau == tau)
        o = c->pt;
    else
        point(c, tau, &o);
    s->ind_tau = tau; /* the indicators there, for the next step */
    indicators_at(s, p, &o, s->ind_g, s->ind_dg);
    s->t = t;
    s->u = s->seg_u + s->seg_du * tau;
    s->x1 = o.x1;
    s->v1 = o.v1;
    s->x2 = o.x2;
    s->v2 = o.v2;
    s->a1 = o.a1;
    s->a2 = o.a2;
    s->f = s->mode == FR_STUCK ? o.hold : c->fric;
    s->theta = (p->m1 * o.x1 + p->m2 * o.x2) * c->inv_M;
    s->dtheta = (p->m1 * o.v1 + p->m2 * o.v2) * c->inv_M;
    s->q = p->m1 * (o.x2 - o.x1) * c->inv_M;
    s->dq = p->m1 * (o.v2 - o.v1) * c->inv_M;
}

/* Parameter ranges of Kim & Singh (2005) Eq. 1-3: m1, m2 > 0; k, c, fc >= 0; fs >= fc. */
int fosc_check_params(const FloatingOscillatorParams *p, char *msg, size_t msg_len) {
    if (fr_check_lower_bound("m1", p->m1, 0.0, NULL, 1, "kg", msg, msg_len)) return 1;
    if (fr_check_lower_bound("m2", p->m2, 0.0, NULL, 1, "kg", msg, msg_len)) return 1;
    if (fr_check_lower_bound("k", p->k, 0.0, NULL, 0, "N/m", msg, msg_len)) return 1;
    if (fr_check_lower_bound("c", p->c, 0.0, NULL, 0, "N s/m", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fc", p->fc, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, 0.0, NULL, 0, "N", msg, msg_len)) return 1;
    if (fr_check_lower_bound("fs", p->fs, p->fc, "fc", 0, "N", msg, msg_len)) return 1;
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
    else
        s->mode = at_rest(p, u0, 0.0, x1, x2, v2);
    Osc c;
    osc_constants(&c, s, p);
    begin_segment(s, &c, t0, u0, 0.0);
    evaluate(s, &c, t0);
}

/* One communication step of Kim & Singh (2005) Eq. 1 under an affine input, through all events. */
int fosc_step(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t_start, double h, double u0,
              double du) {
    if (!isfinite(t_start) || !isfinite(h) || !(h > 0.0) || !isfinite(u0) || !isfinite(du)) return FR_ERR_INPUT;
    const double t_end = t_start + h;
    Osc c;
    osc_constants(&c, s, p);
    if (du != 0.0 || s->seg_du != 0.0 || u0 != s->seg_u) { /* input changed: new segment, re-decide at rest */
        s->t = t_start;
        if (!c.frictionless && (s->mode == FR_STUCK || s->v1 == 0.0)) {
            s->v1 = 0.0;
            set_mode(s, t_start, at_rest(p, u0, du, s->x1, s->x2, s->v2));
        }
        begin_segment(s, &c, t_start, u0, du);
    } else {
        segment_constants(&c);
    }
    double t = t_start;
    int status = FR_OK;
    for (int n = 0;; ++n) {
        double tau;
        if (!next_event(s, &c, t - s->seg_t, t_end - s->seg_t, &tau)) break;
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
    }
    evaluate(s, &c, status == FR_OK ? t_end : t);
    if (status == FR_OK && !(isfinite(s->x1) && isfinite(s->v1) && isfinite(s->x2) && isfinite(s->v2)))
        status = FR_ERR_NONFINITE;
    return status;
}
