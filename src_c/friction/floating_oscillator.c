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

typedef struct {
    const FloatingOscillatorState *s;
    const FloatingOscillatorParams *p;
} OscCtx;

static int frictionless(const FloatingOscillatorParams *p) { return !(p->fs > 0.0); }

static double friction_sliding(const FloatingOscillatorState *s, const FloatingOscillatorParams *p)
{
    return frictionless(p) ? 0.0 : fr_coulomb(s->mode, p->fc);
}

/* Holding force on mass 1 at rest, Kim & Singh (2005) Eq. 4 with the damper: u + k (x2 - x1) + c x2'. */
static double holding_force(const FloatingOscillatorParams *p, double u, double x1, double x2, double v2)
{
    return u + p->k * (x2 - x1) + p->c * v2;
}

static double band(const FloatingOscillatorParams *p, double u, double x1, double x2, double v2)
{
    return FR_TOL_REL * (p->fs + fabs(u) + fabs(p->k * (x2 - x1)) + fabs(p->c * v2));
}

/* Slip phase from the segment origin, Kim & Singh (2005) Eq. 7-8 with the damper: rigid mode
 * theta'' = P/M and flexible mode q'' + (c/mu) q' + (k/mu) q = -P/M, P = u0 + du t - fc sgn(v1), mu = m1 m2/M;
 * x1 = theta - (m2/m1) q, x2 = theta + q, all as increments from the origin. */
static void slip(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, double tau, Point *o)
{
    const double M = p->m1 + p->m2, mu = p->m1 * p->m2 / M, rho = p->m2 / p->m1;
    const double P0 = s->seg_u - friction_sliding(s, p), P1 = s->seg_du;
    const double e0 = s->seg_x2 - s->seg_x1, de0 = s->seg_v2 - s->seg_v1;
    const double q0 = p->m1 * e0 / M, dq0 = p->m1 * de0 / M;
    const double dtheta0 = (p->m1 * s->seg_v1 + p->m2 * s->seg_v2) / M;
    const double alpha = p->c / mu, kappa = p->k / mu;
    FrModalIncrement r;
    fr_modal_increment(alpha, kappa, dq0, -P0 / M - alpha * dq0 - kappa * q0, -P1 / M, tau, &r);
    const double r_theta = 0.5 * P1 / M * tau * tau;       /* theta' - theta'0 - tau theta''0 */
    const double d_theta = tau * (dtheta0 + tau * (0.5 * P0 + P1 * tau / 6.0) / M);
    const double dd_theta = tau * P0 / M + r_theta;        /* theta' - theta'0 */
    o->x1 = s->seg_x1 + d_theta - rho * r.dy;
    o->x2 = s->seg_x2 + d_theta + r.dy;
    o->v1 = r.small ? s->seg_v1 + (tau * s->seg_a1 + (r_theta - rho * r.rv)) : s->seg_v1 + (dd_theta - rho * r.dv);
    o->v2 = s->seg_v2 + dd_theta + r.dv;
    const double e = e0 + (1.0 + rho) * r.dy, de = de0 + (1.0 + rho) * r.dv;
    const double spring = p->k * e + p->c * de;
    const double u = s->seg_u + P1 * tau;
    o->a1 = (u - friction_sliding(s, p) + spring) / p->m1;
    o->a2 = -spring / p->m2;
    o->hold = u + spring;
    o->dhold = P1 + p->k * de + p->c * (r.a * (1.0 + rho));
}

/* Stuck phase from the segment origin, Kim & Singh (2005) Eq. 55 with the damper: x1 held,
 * m2 eta'' + c eta' + k eta = 0, hold = u + k eta + c eta' (Eq. 4). */
static void stuck(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, double tau, Point *o)
{
    const double e0 = s->seg_x2 - s->seg_x1, de0 = s->seg_v2;
    const double alpha = p->c / p->m2, kappa = p->k / p->m2;
    FrModalIncrement r;
    fr_modal_increment(alpha, kappa, de0, -(alpha * de0 + kappa * e0), 0.0, tau, &r);
    o->x1 = s->seg_x1;
    o->v1 = 0.0;
    o->a1 = 0.0;
    o->x2 = s->seg_x2 + r.dy;
    o->v2 = s->seg_v2 + r.dv;
    o->a2 = r.a;
    o->hold = s->seg_hold + s->seg_du * tau + p->k * r.dy + p->c * r.dv;
    o->dhold = s->seg_du + p->k * o->v2 + p->c * o->a2;
}

static void point(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, double tau, Point *o)
{
    if (s->mode == FR_STUCK)
        stuck(s, p, tau, o);
    else
        slip(s, p, tau, o);
}

/* Slip -> rest: sgn(v1) v1 falls below zero. Stuck -> slip: fs + tol -/+ hold falls below zero. */
static void indicators(const void *ctx, double tau, double *g, double *dg)
{
    const OscCtx *c = ctx;
    Point o;
    point(c->s, c->p, tau, &o);
    if (c->s->mode == FR_STUCK) {
        const double lim = c->p->fs + c->s->seg_tol;
        g[0] = lim - o.hold;
        dg[0] = -o.dhold;
        g[1] = lim + o.hold;
        dg[1] = o.dhold;
    } else {
        g[0] = (double)c->s->mode * o.v1;
        dg[0] = (double)c->s->mode * o.a1;
    }
}

/* Mode of mass 1 at rest (Kim & Singh 2005, Eq. 3-4): hold = u + k eta + c eta', and its rate while held. */
static FrictionMode at_rest(const FloatingOscillatorParams *p, double u, double du, double x1, double x2,
                            double v2)
{
    const double e = x2 - x1;
    const double hold = holding_force(p, u, x1, x2, v2);
    const double a2 = -(p->k * e + p->c * v2) / p->m2;
    const double dhold = du + p->k * v2 + p->c * a2;
    return fr_mode_at_rest(hold, dhold, p->fs, band(p, u, x1, x2, v2));
}

static void set_mode(FloatingOscillatorState *s, double t, FrictionMode m)
{
    if (m == s->mode) return;
    const FrictionMode old = s->mode;
    s->mode = m;
    s->events += 1;
    s->t_last_event = t;
    if (s->on_event != NULL) s->on_event(s->event_ctx, t, (int)old, (int)m);
}

/* New segment origin at time t: the current physical state and mode, input u0 + du (t' - t). */
static void begin_segment(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t, double u0,
                          double du)
{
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
    double a1 = (u0 - friction_sliding(s, p) + p->k * (s->x2 - s->x1) + p->c * (s->v2 - s->v1)) / p->m1;
    if (s->mode == FR_STUCK)
        a1 = 0.0;
    else if (!frictionless(p) && s->v1 == 0.0 && (double)s->mode * a1 < 0.0)
        a1 = 0.0; /* sliding off from rest with a net force inside the round-off band: zero acceleration */
    s->seg_a1 = a1;
}

/* Next event in (ta, tb] of segment time, sampled at 1/8 of the period of the active mode. */
static int next_event(const FloatingOscillatorState *s, const FloatingOscillatorParams *p, double ta, double tb,
                      double *tau)
{
    if (frictionless(p) || !(tb > ta)) return 0;
    const OscCtx c = {s, p};
    const int stuck_phase = s->mode == FR_STUCK;
    const double kappa = stuck_phase ? p->k / p->m2 : p->k * (p->m1 + p->m2) / (p->m1 * p->m2);
    int which;
    return fr_first_event(indicators, &c, stuck_phase ? 2 : 1, ta, tb, fr_modal_sample_interval(kappa),
                          2.0 * DBL_EPSILON * fabs(s->seg_t), tau, &which);
}

/* Outputs at time t of the current segment. */
static void evaluate(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t)
{
    const double tau = t - s->seg_t;
    Point o;
    point(s, p, tau, &o);
    const double M = p->m1 + p->m2;
    s->t = t;
    s->u = s->seg_u + s->seg_du * tau;
    s->x1 = o.x1;
    s->v1 = o.v1;
    s->x2 = o.x2;
    s->v2 = o.v2;
    s->a1 = o.a1;
    s->a2 = o.a2;
    s->f = s->mode == FR_STUCK ? o.hold : friction_sliding(s, p);
    s->theta = (p->m1 * o.x1 + p->m2 * o.x2) / M;
    s->dtheta = (p->m1 * o.v1 + p->m2 * o.v2) / M;
    s->q = p->m1 * (o.x2 - o.x1) / M;
    s->dq = p->m1 * (o.v2 - o.v1) / M;
}

int fosc_check_params(const FloatingOscillatorParams *p, char *msg, size_t msg_len)
{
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
               double x2, double v2, double u0)
{
    s->t = t0;
    s->x1 = x1;
    s->v1 = v1;
    s->x2 = x2;
    s->v2 = v2;
    s->events = 0;
    s->t_last_event = NAN;
    s->on_event = NULL;
    s->event_ctx = NULL;
    if (frictionless(p))
        s->mode = (v1 < 0.0 || (v1 == 0.0 && u0 < 0.0)) ? FR_SLIDING_BACKWARD : FR_SLIDING_FORWARD;
    else if (v1 > 0.0)
        s->mode = FR_SLIDING_FORWARD;
    else if (v1 < 0.0)
        s->mode = FR_SLIDING_BACKWARD;
    else
        s->mode = at_rest(p, u0, 0.0, x1, x2, v2);
    begin_segment(s, p, t0, u0, 0.0);
    evaluate(s, p, t0);
}

/* One communication step of Kim & Singh (2005) Eq. 1 under an affine input, through all events. */
int fosc_step(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t_start, double h, double u0,
              double du)
{
    if (!isfinite(t_start) || !isfinite(h) || !(h > 0.0) || !isfinite(u0) || !isfinite(du)) return FR_ERR_INPUT;
    const double t_end = t_start + h;
    if (du != 0.0 || s->seg_du != 0.0 || u0 != s->seg_u) { /* input changed: new segment, re-decide at rest */
        s->t = t_start;
        if (!frictionless(p) && (s->mode == FR_STUCK || s->v1 == 0.0)) {
            s->v1 = 0.0;
            set_mode(s, t_start, at_rest(p, u0, du, s->x1, s->x2, s->v2));
        }
        begin_segment(s, p, t_start, u0, du);
    }
    double t = t_start;
    int status = FR_OK;
    for (int n = 0;; ++n) {
        double tau;
        if (!next_event(s, p, t - s->seg_t, t_end - s->seg_t, &tau)) break;
        if (n >= FR_MAX_EVENTS_PER_STEP) {
            status = FR_ERR_TOO_MANY_EVENTS;
            break;
        }
        double t_ev = s->seg_t + tau;
        t_ev = t_ev > t_end ? t_end : (t_ev < t ? t : t_ev);
        const double u_ev = s->seg_u + s->seg_du * tau;
        Point o;
        point(s, p, tau, &o);
        s->x1 = o.x1;
        s->x2 = o.x2;
        s->v2 = o.v2;
        s->v1 = 0.0; /* the event state: mass 1 at rest */
        s->t = t_ev;
        set_mode(s, t_ev, at_rest(p, u_ev, s->seg_du, s->x1, s->x2, s->v2));
        begin_segment(s, p, t_ev, u_ev, s->seg_du);
        t = t_ev;
    }
    evaluate(s, p, status == FR_OK ? t_end : t);
    if (status == FR_OK && !(isfinite(s->x1) && isfinite(s->v1) && isfinite(s->x2) && isfinite(s->v2)))
        status = FR_ERR_NONFINITE;
    return status;
}
