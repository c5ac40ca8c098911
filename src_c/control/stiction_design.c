/* Stiction-aware pulse profile, Kim & Singh (2005) Sec. 7 -- see stiction_design.h.
 *
 * Modal coordinates (Eq. 7-8): x1 = theta - (m2/m1) q, x2 = theta + q, i.e.
 *   theta = (m1 x1 + m2 x2)/M,  q = m1 (x2 - x1)/M,  M = m1 + m2,
 *   theta'' = (u - f)/M,  q'' + omega^2 q = -(u - f)/M.
 *
 * Corrections to the converted text of the paper (each derived from the equations of motion):
 *  - Eq. 44: the bars are misplaced; the stick condition is |k (x2 - x1)| <= fs on [tau, T3].
 *  - Eq. 46-48, 50-54, 57, 60-62, 64, 66 agree with the derivation and are used as printed.
 *  - Eq. 59-64 use negative steps at T1 and T2 (u = A0 - A1 H(t-T1) - A2 H(t-T2)), unlike Eq. 11-13;
 *    Eq. 59 (A0 - A1 - A2 = 0) therefore makes the input zero from T2 on. We substitute A2 = A0 - A1
 *    into Eq. 62, which leaves a 2x2 system for A0, A1.
 *  - Eq. 63 needs theta'(tau) (derivative of Eq. 64), not theta(tau).
 *  - Eq. 65: x1''(tau) read as the physical acceleration (kpsi0 - fc)/m1 ignores that A0, A1 and psi
 *    change with tau and converges only linearly (~0.4 per step in the paper's case); we use the total
 *    derivative d v1(tau)/d tau along the family of Eq. 57/62 solutions (quadratic convergence).
 *  - Eq. 68: the sine term has the wrong sign. While mass 1 is stuck, psi = x2 - x1 solves
 *    m2 psi'' + k psi = 0, psi = psi0 cos ws s + psi0' sin(ws s)/ws, and the input cancelling the spring
 *    force on mass 1 is u = -k psi = -k [psi0 cos ws s + psi0' sin(ws s)/ws], s = t - tau.
 *  - Eq. 69: with constant u = c the holding force c + k psi(t) stays within +-fs iff
 *    -fs - min(k psi) <= c <= fs - max(k psi). The paper's c = max(u68) = -min(k psi) (valid when
 *    max(u68) - min(u68) < fs) lies in that interval; we take its centre, c = -(max + min of k psi)/2,
 *    admissible iff max(k psi) - min(k psi) <= 2 fs, with the largest margin to breakaway. */
#include "stiction_design.h"

#include "fr_modal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define OUTER_MAX 5000
#define INNER_MAX 200
#define TAU_MAX 60

typedef struct {
    double m1, m2, M, k, fc, fs, u_max, w, ws;
    double d, T1, T2, T3, T4;
    int from_state;              /* the move starts from a measured state (stiction_design_from) */
    double psi_i, v2_i;          /* x2 - x1 [m] and v2 [m/s] at t = 0, mass 1 at rest */
    double th0, dth0, q0, dq0;   /* their modal coordinates relative to x1(0) (Eq. 7-8) */
} Ctx;

typedef struct {
    double theta, dtheta, q, dq;
} ModalState;

/* g(s) = a + b s + C cos(w s) + D sin(w s) on local time s >= 0 */
typedef struct {
    double a, b, C, D, w;
} AffineSinusoid;

static const double PI = 3.14159265358979323846;

/* ----------------------------------------------------------------------------------------------- */
/* Closed-form pieces                                                                              */
/* ----------------------------------------------------------------------------------------------- */

/* Closed-form slip phase of the floating oscillator (Eq. 7): rigid mode theta and flexible mode q
 * under the constant net force F = u - fc sgn(v1), for a time h (the friction core's modal closed form). */
static void slip_propagate(const Ctx *c, double F, double h, ModalState *s)
{
    FrModalIncrement r;
    fr_modal_increment(0.0, c->w * c->w, s->dq, -F / c->M - c->w * c->w * s->q, 0.0, h, &r);
    s->theta += s->dtheta * h + 0.5 * F * h * h / c->M;
    s->dtheta += F * h / c->M;
    s->q += r.dy;
    s->dq += r.dv;
}

/* v1(s) = theta' - (m2/m1) q' during a slip phase started in state s0 with net force F. */
static AffineSinusoid slip_velocity1(const Ctx *c, const ModalState *s0, double F)
{
    const double r = c->m2 / c->m1;
    const double Q = s0->q + F / (c->M * c->w * c->w);
    AffineSinusoid g = { s0->dtheta, F / c->M, -r * s0->dq, r * c->w * Q, c->w };
    return g;
}

static double as_eval(const AffineSinusoid *g, double s)
{
    return g->a + g->b * s + g->C * cos(g->w * s) + g->D * sin(g->w * s);
}

/* Visit the critical points of g in (lo, hi): g'(s) = b + w R cos(w s + beta) = 0 with
 * R = hypot(C, D), beta = atan2(C, D). Returns min (want_min) or max of g over them, or +-INFINITY. */
static double as_critical_extreme(const AffineSinusoid *g, double lo, double hi, int want_min)
{
    double best = want_min ? INFINITY : -INFINITY;
    const double R = hypot(g->C, g->D);
    if (R == 0.0 || hi <= lo) {
        return best;
    }
    const double rho = -g->b / (g->w * R);
    if (fabs(rho) > 1.0) {
        return best;
    }
    const double alpha = acos(rho), beta = atan2(g->C, g->D), period = 2.0 * PI / g->w;
    for (int sign = -1; sign <= 1; sign += 2) {
        const double s0 = (sign * alpha - beta) / g->w;
        for (double s = s0 + ceil((lo - s0) / period) * period; s < hi; s += period) {
            if (s > lo) {
                const double v = as_eval(g, s);
                best = want_min ? fmin(best, v) : fmax(best, v);
            }
        }
    }
    return best;
}

/* Exact min and max of g over [0, h]. */
static void as_extrema(const AffineSinusoid *g, double h, double *gmin, double *gmax)
{
    const double e0 = as_eval(g, 0.0), e1 = as_eval(g, h);
    *gmin = fmin(fmin(e0, e1), as_critical_extreme(g, 0.0, h, 1));
    *gmax = fmax(fmax(e0, e1), as_critical_extreme(g, 0.0, h, 0));
}

/* psi(s) = x2 - x1 while mass 1 is stuck (Eq. 55), s = t - tau. */
static double stuck_psi(double psi0, double dpsi0, double ws, double s)
{
    return psi0 * cos(ws * s) + dpsi0 * sin(ws * s) / ws;
}

/* ----------------------------------------------------------------------------------------------- */
/* Inner iteration of Fig. 11: eta0, eta0', A3 and Tc for a given stuck position x1s (Eq. 48-54)     */
/* ----------------------------------------------------------------------------------------------- */
typedef struct {
    double A3, eta0, deta0, Tc;
} Coast;

enum { COAST_OK = 0, COAST_SINGULAR = 1, COAST_NO_ROOT = 2, COAST_BACKWARD = 3 };

/* One pass of Eq. 52-53, 48, 49, 54: from a trial coasting time Tc_in (which fixes q(T4), q'(T4)) to
 * A3, eta0, eta0' and the coasting time co->Tc these imply. Tc_in = 0 gives q(T4) = q'(T4) = 0, the
 * paper's starting point. On COAST_NO_ROOT / COAST_BACKWARD, *detail is the discriminant / theta'(T4). */
static int coast_pass(const Ctx *c, double x1s, double Tc_in, Coast *co, double *detail)
{
    const double D4 = c->T4 - c->T3, w = c->w, M = c->M, m1 = c->m1, m2 = c->m2, fc = c->fc;
    const double cs = cos(w * D4), sn = sin(w * D4);
    const double q4 = -fc * (cos(w * Tc_in) - 1.0) / (w * w * M); /* Eq. 52 */
    const double dq4 = -fc * sin(w * Tc_in) / (w * M);            /* Eq. 53 */
    /* Eq. 48: eta0 = a0 + b0 A3, eta0' = a1 + b1 A3 */
    const double a0 = fc * (1.0 - cs) / (m1 * w * w) + M / m1 * (cs * q4 - sn * dq4 / w);
    const double a1 = -fc * sn / (m1 * w) + M / m1 * (w * sn * q4 + cs * dq4);
    const double b0 = (cs - 1.0) / (m1 * w * w), b1 = sn / (m1 * w);
    /* Eq. 50-51: theta(T4) = P0 + P1 A3, theta'(T4) = V0 + V1 A3 */
    const double V0 = (-fc * D4 + m2 * a1) / M, V1 = (D4 + m2 * b1) / M;
    const double P0 = x1s - fc * D4 * D4 / (2.0 * M) + m2 / M * (a0 + a1 * D4);
    const double P1 = D4 * D4 / (2.0 * M) + m2 / M * (b0 + b1 * D4);
    if (!(fabs(V1) > 0.0)) {
        return COAST_SINGULAR;
    }
    /* Eq. 49 in v = theta'(T4): P0 + P1 (v - V0)/V1 + M v^2/(2 fc) = d; take the larger root */
    const double qa = M / (2.0 * fc), qb = P1 / V1, qc = P0 - qb * V0 - c->d;
    const double disc = qb * qb - 4.0 * qa * qc;
    if (!(disc >= 0.0)) {
        *detail = disc;
        return COAST_NO_ROOT;
    }
    const double sq = sqrt(disc);
    const double v = qb >= 0.0 ? -2.0 * qc / (qb + sq) : (-qb + sq) / (2.0 * qa);
    if (!(v > 0.0)) {
        *detail = v;
        return COAST_BACKWARD;
    }
    co->A3 = (v - V0) / V1;
    co->eta0 = a0 + b0 * co->A3;
    co->deta0 = a1 + b1 * co->A3;
    co->Tc = M * v / fc; /* Eq. 54 */
    return COAST_OK;
}

/* Inner iteration of Fig. 11 for a given stuck position x1s: repeat Eq. 52-54/48/49 until the coasting
 * time (hence q(T4), q'(T4)) converges, i.e. solve Tc = G(Tc). The plain repetition has slope G' near
 * -0.9 in the paper's d = 1 mm case, so each step is relaxed by the secant estimate 1/(1 - G') of the
 * optimal gain. If that fails (Eq. 49 without a forward root along the way, or no convergence), G(Tc) - Tc
 * is scanned over (0, Tc_max] and the first sign change is refined by bisection (safeguard not
 * in the paper). *Tc: start value on entry (0 = the paper's q(T4) = q'(T4) = 0), result on exit. */
static int coast_design(const Ctx *c, double x1s, double *Tc, Coast *co, StictionDesign *out)
{
    double detail = 0.0;
    int why = COAST_OK;
    double x = *Tc, x_prev = NAN, g_prev = NAN;
    for (int it = 0; it < INNER_MAX; ++it) {
        why = coast_pass(c, x1s, x, co, &detail);
        if (why != COAST_OK) {
            break;
        }
        const double g = co->Tc;
        if (fabs(g - x) <= 1e-14 * g) {
            *Tc = g;
            return SD_OK;
        }
        double lambda = 1.0;
        if (isfinite(x_prev) && x != x_prev) {
            const double slope = (g - g_prev) / (x - x_prev);
            if (slope < 0.95) {
                lambda = fmin(1.0 / (1.0 - slope), 10.0);
            }
        }
        x_prev = x, g_prev = g;
        x += lambda * (g - x);
    }
    if (why == COAST_SINGULAR) {
        snprintf(out->message, sizeof out->message,
                 "Eq. 49 singular: theta'(T4) does not depend on A3 (T4 - T3 = %.6g s)", c->T4 - c->T3);
        out->status = SD_SINGULAR;
        return SD_SINGULAR;
    }
    /* safeguard: scan H(Tc) = G(Tc) - Tc */
    enum { N_SCAN = 512 };
    const double Tc_max = isfinite(c->u_max) ? c->u_max * c->T4 / c->fc : 50.0 * c->T4;
    double lo = NAN, h_lo = NAN;
    for (int i = 1; i <= N_SCAN; ++i) {
        const double t = Tc_max * (double)i / N_SCAN;
        const int w = coast_pass(c, x1s, t, co, &detail);
        if (w != COAST_OK) {
            why = w;
            lo = NAN;
            continue;
        }
        const double h = co->Tc - t;
        if (isfinite(lo) && (h_lo <= 0.0) != (h <= 0.0)) {
            double hi = t;
            for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) { /* bisection on a bracket where G exists */
                const double mid = 0.5 * (lo + hi);
                if (coast_pass(c, x1s, mid, co, &detail) != COAST_OK) {
                    break;
                }
                if ((co->Tc - mid <= 0.0) == (h_lo <= 0.0)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if (coast_pass(c, x1s, 0.5 * (lo + hi), co, &detail) == COAST_OK &&
                fabs(co->Tc - 0.5 * (lo + hi)) <= 1e-12 * co->Tc) {
                *Tc = co->Tc;
                return SD_OK;
            }
        }
        lo = t, h_lo = h;
    }
    if (why == COAST_NO_ROOT) {
        snprintf(out->message, sizeof out->message,
                 "Eq. 49 has no real A3 (discriminant %.6g) for x1s = %.6g m", detail, x1s);
    } else if (why == COAST_BACKWARD) {
        snprintf(out->message, sizeof out->message,
                 "Eq. 49: no forward coasting, theta'(T4) = %.6g m/s <= 0 for x1s = %.6g m", detail, x1s);
    } else {
        snprintf(out->message, sizeof out->message,
                 "inner iteration Eq. 48-54 found no coasting time Tc in (0, %.6g] s for x1s = %.6g m", Tc_max,
                 x1s);
    }
    out->status = SD_INFEASIBLE;
    return SD_INFEASIBLE;
}

/* ----------------------------------------------------------------------------------------------- */
/* Newton iteration on tau (Eq. 57-66)                                                              */
/* ----------------------------------------------------------------------------------------------- */
typedef struct {
    double A0, A1, psi0, dpsi0, F, dF, x1tau;
} TauEval;

/* Solve Eq. 57 and Eq. 62 (with A2 = A0 - A1) at this tau; F = v1(tau) (Eq. 63) and dF/dtau. */
static int tau_eval(const Ctx *c, double eta0, double deta0, double tau, TauEval *e)
{
    const double w = c->w, ws = c->ws, M = c->M, m1 = c->m1, fc = c->fc;
    const double h = c->T3 - tau;
    e->psi0 = cos(ws * h) * eta0 - sin(ws * h) * deta0 / ws; /* Eq. 57 */
    e->dpsi0 = ws * sin(ws * h) * eta0 + cos(ws * h) * deta0;
    const double c0 = cos(w * tau), c1 = cos(w * (tau - c->T1)), c2 = cos(w * (tau - c->T2));
    const double s0 = sin(w * tau), s1 = sin(w * (tau - c->T1)), s2 = sin(w * (tau - c->T2));
    /* Eq. 62 rows 2-3 with A2 = A0 - A1: B [A0; A1] = r */
    const double B11 = c0 - c2, B12 = c2 - c1, B21 = s0 - s2, B22 = s2 - s1;
    double r1 = m1 * w * w * e->psi0 - fc * (1.0 - c0);
    double r2 = -m1 * w * e->dpsi0 + fc * s0;
    double qf = 0.0, dqf = 0.0; /* free flexible response of the initial state at tau (zero from rest) */
    if (c->from_state) {
        qf = c->q0 * c0 + c->dq0 * s0 / w;
        dqf = -c->q0 * w * s0 + c->dq0 * c0;
        r1 -= M * w * w * qf;
        r2 += M * w * dqf;
    }
    const double det = B11 * B22 - B12 * B21;
    const double scale = (fabs(B11) + fabs(B12)) * (fabs(B21) + fabs(B22));
    if (!(fabs(det) > 1e-12 * scale)) {
        return SD_SINGULAR;
    }
    e->A0 = (r1 * B22 - B12 * r2) / det;
    e->A1 = (B11 * r2 - r1 * B21) / det;
    /* theta'(tau) = [A0 tau - A1 (tau - T1) - A2 (tau - T2) - fc tau]/M = [A0 T2 - A1 (T2 - T1) - fc tau]/M */
    const double dth = (e->A0 * c->T2 - e->A1 * (c->T2 - c->T1) - fc * tau) / M;
    const double A2 = e->A0 - e->A1;
    const double th = (e->A0 * tau * tau - e->A1 * (tau - c->T1) * (tau - c->T1) -
                       A2 * (tau - c->T2) * (tau - c->T2) - fc * tau * tau) / (2.0 * M); /* Eq. 64 */
    e->F = dth - c->m2 / M * e->dpsi0;    /* Eq. 63 with Eq. 58 */
    e->x1tau = th - c->m2 / M * e->psi0; /* Eq. 66 */
    if (c->from_state) { /* free rigid motion theta(0) + theta'(0) t */
        e->F += c->dth0;
        e->x1tau += c->th0 + c->dth0 * tau;
    }
    /* total derivative: dpsi0/dtau = dpsi0, d(dpsi0)/dtau = -ws^2 psi0; dA = B^-1 (dr - dB A) */
    double dr1 = m1 * w * w * e->dpsi0 - fc * w * s0;
    double dr2 = m1 * w * ws * ws * e->psi0 + fc * w * c0;
    if (c->from_state) {
        dr1 -= M * w * w * dqf;
        dr2 -= M * w * w * w * qf;
    }
    const double dB11 = w * (-s0 + s2), dB12 = w * (s1 - s2), dB21 = w * (c0 - c2), dB22 = w * (c2 - c1);
    const double g1 = dr1 - dB11 * e->A0 - dB12 * e->A1, g2 = dr2 - dB21 * e->A0 - dB22 * e->A1;
    const double dA0 = (g1 * B22 - B12 * g2) / det, dA1 = (B11 * g2 - g1 * B21) / det;
    e->dF = (dA0 * c->T2 - dA1 * (c->T2 - c->T1) - fc) / M + c->m2 / M * ws * ws * e->psi0;
    return SD_OK;
}

/* Eq. 65 from the warm start *tau. The iterate may leave (T2, T3) while the outer iteration is still
 * far from its fixed point (the formulas stay analytic there); it is only kept inside (0, T4). The
 * final tau is checked against (T2, T3) by the caller. Returns SD_OK, SD_SINGULAR or SD_NO_CONVERGENCE
 * (no message: the caller falls back to the bracketing search). */
static int tau_newton(const Ctx *c, double eta0, double deta0, double *tau, TauEval *e, int *iters)
{
    for (int it = 0; it < TAU_MAX; ++it) {
        if (tau_eval(c, eta0, deta0, *tau, e) != SD_OK) {
            return SD_SINGULAR;
        }
        ++*iters;
        double next = *tau - e->F / e->dF; /* Eq. 65 with the total derivative */
        if (!isfinite(next)) {
            return SD_NO_CONVERGENCE;
        }
        /* keep the iterate inside (0, T4): halve the distance to a violated bound (never "converged") */
        int clamped = 1;
        if (next <= 0.0) {
            next = 0.5 * *tau;
        } else if (next >= c->T4) {
            next = 0.5 * (*tau + c->T4);
        } else {
            clamped = 0;
        }
        const double step = next - *tau;
        *tau = next;
        if (!clamped && fabs(step) <= 1e-14 * c->T3) {
            return tau_eval(c, eta0, deta0, *tau, e) == SD_OK ? SD_OK : SD_SINGULAR;
        }
    }
    return SD_NO_CONVERGENCE;
}

/* Solve v1(tau) = 0 for tau in [T2, T3]: Newton (Eq. 65) from the warm start; if that leaves the
 * interval or stalls (the paper gives no safeguard), scan v1(tau) on a grid, take the sign change
 * nearest the warm start and finish with Newton safeguarded by bisection. */
static int tau_solve(const Ctx *c, double x1s, double eta0, double deta0, double *tau, TauEval *e,
                     int *iters, StictionDesign *out)
{
    const double start = *tau;
    if (tau_newton(c, eta0, deta0, tau, e, iters) == SD_OK) {
        return SD_OK;
    }
    enum { N_SCAN = 64 };
    double best_lo = NAN, best_hi = NAN, f_lo = NAN, f_prev = NAN, t_prev = NAN;
    for (int i = 0; i <= N_SCAN; ++i) {
        const double t = c->T2 + (c->T3 - c->T2) * (double)i / N_SCAN;
        if (tau_eval(c, eta0, deta0, t, e) != SD_OK) {
            f_prev = NAN;
            continue;
        }
        ++*iters;
        if (isfinite(f_prev) && (f_prev <= 0.0) != (e->F <= 0.0)) {
            const double mid = 0.5 * (t_prev + t);
            if (isnan(best_lo) || fabs(mid - start) < fabs(0.5 * (best_lo + best_hi) - start)) {
                best_lo = t_prev, best_hi = t, f_lo = f_prev;
            }
        }
        f_prev = e->F, t_prev = t;
    }
    if (isnan(best_lo)) {
        snprintf(out->message, sizeof out->message,
                 "no tau in (T2, T3) = (%.6g, %.6g) s solves v1(tau) = 0 (Eq. 63) for x1s = %.6g m "
                 "(Newton iteration Eq. 65 stalled at tau = %.9g s)", c->T2, c->T3, x1s, *tau);
        out->status = SD_TAU_OUT_OF_RANGE;
        return SD_TAU_OUT_OF_RANGE;
    }
    double lo = best_lo, hi = best_hi, t = 0.5 * (lo + hi);
    for (int it = 0; it < 4 * TAU_MAX; ++it) {
        if (tau_eval(c, eta0, deta0, t, e) != SD_OK) {
            break;
        }
        ++*iters;
        if ((e->F <= 0.0) == (f_lo <= 0.0)) {
            lo = t, f_lo = e->F;
        } else {
            hi = t;
        }
        double next = t - e->F / e->dF;
        if (!(next > lo && next < hi)) {
            next = 0.5 * (lo + hi);
        }
        const double step = next - t;
        t = next;
        if (fabs(step) <= 1e-14 * c->T3 || hi - lo <= 1e-14 * c->T3) {
            *tau = t;
            if (tau_eval(c, eta0, deta0, t, e) != SD_OK) {
                break;
            }
            return SD_OK;
        }
    }
    *tau = t;
    snprintf(out->message, sizeof out->message,
             "iteration on tau (Eq. 63, 65) did not converge (tau = %.9g s, v1(tau) = %.3g m/s)", t, e->F);
    out->status = SD_NO_CONVERGENCE;
    return SD_NO_CONVERGENCE;
}

/* ----------------------------------------------------------------------------------------------- */
/* Checks                                                                                           */
/* ----------------------------------------------------------------------------------------------- */

/* v1 > 0 strictly inside a chain of forward-sliding pieces that starts (v1 = 0) and ends (v1 = 0) at
 * rest; v1 is monotone between critical points, so interior critical points and inner piece ends
 * suffice. Returns the first time where v1 <= 0, or NAN if none. */
static double first_nonpositive_v1(const Ctx *c, ModalState s, const double *t, const double *F, int n)
{
    const double eps = 1e-12 * t[n];
    for (int i = 0; i < n; ++i) {
        const double h = t[i + 1] - t[i];
        const AffineSinusoid g = slip_velocity1(c, &s, F[i]);
        const double lo = as_critical_extreme(&g, eps, h - eps, 1);
        if (lo <= 0.0) {
            return t[i];
        }
        slip_propagate(c, F[i], h, &s);
        if (i + 1 < n && !(s.dtheta - c->m2 / c->m1 * s.dq > 0.0)) {
            return t[i + 1];
        }
    }
    return NAN;
}

/* max |u + k psi| over [tau, T3] for Eq. 68 sampled at tau + n Ts and held. */
static double sampled_holding_force(const StictionDesign *s, double ws)
{
    const double k = s->plant.osc.k, span = s->T[2] - s->tau;
    if (s->Ts == 0.0) {
        return 0.0;
    }
    const double n_int = ceil(span / s->Ts);
    if (n_int > 1e6) { /* bound |psi(t) - psi(t_n)| <= max|psi'| Ts instead of visiting every hold */
        return k * hypot(s->psi0 * ws, s->dpsi0) * s->Ts;
    }
    double worst = 0.0;
    for (long n = 0; s->tau + (double)n * s->Ts < s->T[2]; ++n) {
        const double tn = s->tau + (double)n * s->Ts, h = fmin(s->Ts, s->T[2] - tn);
        const double pn = stuck_psi(s->psi0, s->dpsi0, ws, tn - s->tau);
        const double dpn = -s->psi0 * ws * sin(ws * (tn - s->tau)) + s->dpsi0 * cos(ws * (tn - s->tau));
        /* u + k psi = k [psi(tn + x) - psi(tn)] = k [pn (cos ws x - 1) + dpn sin(ws x)/ws] */
        const AffineSinusoid g = { -k * pn, 0.0, k * pn, k * dpn / ws, ws };
        double lo, hi;
        as_extrema(&g, h, &lo, &hi);
        worst = fmax(worst, fmax(fabs(lo), fabs(hi)));
    }
    return worst;
}

static int bad_number(double x) { return !isfinite(x); }

static int validate(const PulsePlant *p, double d, const double *T, double K_gain,
                    StictionCompensation comp, double Ts, StictionDesign *out)
{
    char *m = out->message;
    const size_t n = sizeof out->message;
    if (bad_number(p->osc.m1) || bad_number(p->osc.m2) || bad_number(p->osc.k) || bad_number(p->osc.fc) ||
        bad_number(p->osc.fs) || isnan(p->u_max) || !(p->osc.m1 > 0.0) || !(p->osc.m2 > 0.0) || !(p->osc.k > 0.0) ||
        !(p->osc.fc > 0.0) || !(p->u_max > 0.0)) {
        snprintf(m, n, "plant: need finite m1, m2, k, fc > 0 and u_max > 0; got m1 = %g kg, m2 = %g kg, "
                 "k = %g N/m, fc = %g N, u_max = %g N", p->osc.m1, p->osc.m2, p->osc.k, p->osc.fc, p->u_max);
        return SD_BAD_INPUT;
    }
    if (!(p->osc.b1 == 0.0)) {
        snprintf(m, n, "plant: viscous friction b1 = %g N s/m, allowed b1 = 0 (the design of Sec. 7 assumes none on "
                 "mass 1)", p->osc.b1);
        return SD_BAD_INPUT;
    }
    if (!(p->osc.c == 0.0)) {
        snprintf(m, n, "plant: damper c = %g N s/m, allowed c = 0 (the design of Sec. 7 assumes no damper between "
                 "the masses)", p->osc.c);
        return SD_BAD_INPUT;
    }
    if (!(p->osc.fs >= p->osc.fc)) {
        snprintf(m, n, "plant: static friction fs = %g N must be >= Coulomb friction fc = %g N", p->osc.fs, p->osc.fc);
        return SD_BAD_INPUT;
    }
    if (bad_number(d) || !(d > 0.0)) {
        snprintf(m, n, "d = %g m must be finite and > 0", d);
        return SD_BAD_INPUT;
    }
    for (int i = 0; i < 4; ++i) {
        if (bad_number(T[i])) {
            snprintf(m, n, "switch time T%d = %g s is not finite", i + 1, T[i]);
            return SD_BAD_INPUT;
        }
    }
    if (!(0.0 < T[0] && T[0] < T[1] && T[1] < T[2] && T[2] < T[3])) {
        snprintf(m, n, "switch times must satisfy 0 < T1 < T2 < T3 < T4; got %g, %g, %g, %g s", T[0], T[1],
                 T[2], T[3]);
        return SD_BAD_INPUT;
    }
    if (bad_number(K_gain) || !(K_gain >= 0.0 && K_gain < 2.0)) {
        snprintf(m, n, "gain K = %g of Eq. 67 must be in (0, 2), or 0 for the secant gain", K_gain);
        return SD_BAD_INPUT;
    }
    if (!(comp == SC_NONE || comp == SC_SAMPLED_EQ68 || comp == SC_CONSTANT_EQ69 || comp == SC_AUTO)) {
        snprintf(m, n, "compensation = %d is not one of SC_NONE, SC_SAMPLED_EQ68, SC_CONSTANT_EQ69, SC_AUTO",
                 (int)comp);
        return SD_BAD_INPUT;
    }
    if (bad_number(Ts) || !(Ts >= 0.0)) {
        snprintf(m, n, "sampling period Ts = %g s must be finite and >= 0", Ts);
        return SD_BAD_INPUT;
    }
    return SD_OK;
}

/* ----------------------------------------------------------------------------------------------- */
/* The design, phase by phase                                                                       */
/* ----------------------------------------------------------------------------------------------- */

/* Phase 0: every result field NaN (or none), the inputs recorded. */
static void sd_clear(StictionDesign *out, double d, const double T[4], double Ts)
{
    memset(out, 0, sizeof *out);
    out->d = d;
    for (int i = 0; i < 4; ++i) {
        out->T[i] = T[i];
        out->A[i] = NAN;
    }
    out->tau = out->x1s = out->Tc = out->Tf = NAN;
    out->psi0 = out->dpsi0 = out->eta0 = out->deta0 = NAN;
    out->spring_force_max = out->u_const = out->holding_force_max = NAN;
    out->spring_force_range[0] = out->spring_force_range[1] = NAN;
    out->compensation = SC_NONE;
    out->Ts = Ts;
}

/* Phase 1: the constants of the plant, the move and the initial state (x0 NULL: at rest). */
static void sd_context(const PulsePlant *p, double d, const double T[4], const double x0[4], Ctx *c)
{
    c->m1 = p->osc.m1, c->m2 = p->osc.m2, c->M = p->osc.m1 + p->osc.m2, c->k = p->osc.k;
    c->fc = p->osc.fc, c->fs = p->osc.fs, c->u_max = p->u_max;
    c->w = sqrt(p->osc.k * c->M / (p->osc.m1 * p->osc.m2));
    c->ws = sqrt(p->osc.k / p->osc.m2);
    c->d = d, c->T1 = T[0], c->T2 = T[1], c->T3 = T[2], c->T4 = T[3];
    c->from_state = x0 != NULL;
    c->psi_i = x0 ? x0[2] - x0[0] : 0.0;
    c->v2_i = x0 ? x0[3] : 0.0;
    c->th0 = c->m2 * c->psi_i / c->M;
    c->dth0 = c->m2 * c->v2_i / c->M;
    c->q0 = c->m1 * c->psi_i / c->M;
    c->dq0 = c->m1 * c->v2_i / c->M;
}

/* Phase 2: the algorithm of Fig. 11, the outer iteration on x1s (Eq. 67) around the inner coast iteration
 * (Eq. 48-54) and the stop time tau (Eq. 57-65). Fills co, e, *tau, *x1s and *converged (the outer iteration
 * met its tolerance); returns SD_OK, or the status of a failed inner step (out->message set). */
static int sd_iterate(const Ctx *c, double K_gain, Coast *co, TauEval *e, double *tau_out, double *x1s_out,
                      int *converged, StictionDesign *out)
{
    double x1s = 0.5 * c->d, tau = 0.5 * (c->T2 + c->T3), Tc = 0.0; /* Tc = 0: q(T4) = q'(T4) = 0 initially */
    double x_prev = NAN, g_prev = NAN; /* last x1s with a complete evaluation, and its x1(tau) */
    int backtracks = 0;
    *converged = 0;
    for (int outer = 0; outer < OUTER_MAX; ++outer) {
        if (coast_design(c, x1s, &Tc, co, out) != SD_OK) {
            /* Safeguard (not in the paper): Eq. 49 has no forward-coasting root when x1s is too far
             * along; halve the last Eq. 67 step (or x1s itself at the start) and try again. */
            if (out->status != SD_INFEASIBLE || ++backtracks > 60) {
                return out->status;
            }
            x1s = isfinite(x_prev) ? x_prev + 0.5 * (x1s - x_prev) : 0.5 * x1s;
            continue;
        }
        if (tau_solve(c, x1s, co->eta0, co->deta0, &tau, e, &out->tau_iterations, out) != SD_OK) {
            return out->status;
        }
        out->outer_iterations = outer + 1;
        const double g = e->x1tau;
        if (fabs(g - x1s) <= 1e-12 * c->d) {
            *converged = 1;
            break;
        }
        double K = K_gain;
        if (K_gain == 0.0) { /* secant estimate of the fixed-point slope s, K = 1/(1 - s) */
            K = 1.0;
            if (isfinite(x_prev) && x1s != x_prev) {
                const double slope = (g - g_prev) / (x1s - x_prev);
                if (slope < 0.95) {
                    K = fmin(1.0 / (1.0 - slope), 10.0);
                }
            }
        }
        x_prev = x1s, g_prev = g;
        x1s += K * (g - x1s); /* Eq. 67 */
    }
    *tau_out = tau;
    *x1s_out = x1s;
    return SD_OK;
}

/* Phase 3: Eq. 44 on [tau, T3] (exact extremes of the spring force k psi) and the compensation applied. */
static void sd_stick_analysis(const Ctx *c, StictionCompensation comp, StictionDesign *out)
{
    const AffineSinusoid g = { 0.0, 0.0, c->k * out->psi0, c->k * out->dpsi0 / c->ws, c->ws };
    double lo, hi;
    as_extrema(&g, c->T3 - out->tau, &lo, &hi);
    out->spring_force_range[0] = lo;
    out->spring_force_range[1] = hi;
    out->spring_force_max = fmax(fabs(lo), fabs(hi));
    out->needs_compensation = out->spring_force_max > c->fs;
    out->u_const = -0.5 * (lo + hi);
    out->holding_force_max = out->spring_force_max; /* SC_NONE until decided below */
    const double hold_const = 0.5 * (hi - lo);
    const double hold_sampled = sampled_holding_force(out, c->ws);
    StictionCompensation use = comp;
    if (comp == SC_AUTO) {
        use = SC_NONE;
        if (out->needs_compensation) {
            use = hold_sampled <= hold_const ? SC_SAMPLED_EQ68 : SC_CONSTANT_EQ69;
        }
    }
    out->compensation = use;
    if (use == SC_SAMPLED_EQ68) {
        out->holding_force_max = hold_sampled;
    } else if (use == SC_CONSTANT_EQ69) {
        out->holding_force_max = hold_const;
    }
}

static int sd_fail(StictionDesign *out, int status)
{
    out->status = status;
    return status;
}

/* Phase 4: the conditions a design must meet: tau in (T2, T3), every input level (compensation included)
 * within u_max, breakaway at 0 and T3 (Eq. 3-4: A0 + k (x2 - x1)(0) > fs, A3 + k eta0 > fs), v1 > 0 inside
 * every sliding interval, Eq. 44 (or the compensation's holding force) on [tau, T3]. */
static int sd_check(const Ctx *c, StictionDesign *out)
{
    char *m = out->message;
    const size_t n = sizeof out->message;
    const double T2 = c->T2, T3 = c->T3, tau = out->tau, fs = c->fs, f0 = c->k * c->psi_i;
    if (!(T2 < tau && tau < T3)) {
        snprintf(m, n, "tau = %.9g s outside (T2, T3) = (%g, %g) s", tau, T2, T3);
        return sd_fail(out, SD_TAU_OUT_OF_RANGE);
    }
    const double lev[3] = { out->A[0], out->A[0] - out->A[1], out->A[3] };
    const char *name[3] = { "A0", "A0 - A1", "A3" };
    for (int i = 0; i < 3; ++i) {
        if (!(fabs(lev[i]) <= c->u_max)) {
            snprintf(m, n, "input level %s = %.6g N exceeds u_max = %g N", name[i], lev[i], c->u_max);
            return sd_fail(out, SD_AMPLITUDE_LIMIT);
        }
    }
    double comp_peak = 0.0;
    if (out->compensation == SC_SAMPLED_EQ68) {
        comp_peak = out->spring_force_max;
    } else if (out->compensation == SC_CONSTANT_EQ69) {
        comp_peak = fabs(out->u_const);
    }
    if (comp_peak > c->u_max) {
        snprintf(m, n, "compensation input reaches %.6g N, above u_max = %g N", comp_peak, c->u_max);
        return sd_fail(out, SD_AMPLITUDE_LIMIT);
    }
    if (!c->from_state && !(out->A[0] > fs)) {
        snprintf(m, n, "A0 = %.6g N <= fs = %g N: mass 1 does not break away at t = 0", out->A[0], fs);
        return sd_fail(out, SD_INFEASIBLE);
    }
    if (c->from_state && !(out->A[0] + f0 > fs)) {
        snprintf(m, n, "A0 + k (x2 - x1)(0) = %.6g N + %.6g N <= fs = %g N: mass 1 does not break away at t = 0",
                 out->A[0], f0, fs);
        return sd_fail(out, SD_INFEASIBLE);
    }
    if (!(out->A[3] + c->k * out->eta0 > fs)) {
        snprintf(m, n, "A3 + k eta0 = %.6g N <= fs = %g N: mass 1 does not break away at T3",
                 out->A[3] + c->k * out->eta0, fs);
        return sd_fail(out, SD_INFEASIBLE);
    }
    const ModalState start = { c->th0, c->dth0, c->q0, c->dq0 }; /* rest: all zero */
    const double t1[4] = { 0.0, c->T1, T2, tau };
    const double F1[3] = { out->A[0] - c->fc, out->A[0] - out->A[1] - c->fc, -c->fc };
    double bad = first_nonpositive_v1(c, start, t1, F1, 3);
    if (isnan(bad)) {
        const ModalState s3 = { out->x1s + c->m2 / c->M * out->eta0, c->m2 / c->M * out->deta0,
                                c->m1 / c->M * out->eta0, c->m1 / c->M * out->deta0 };
        const double t2[3] = { T3, c->T4, out->Tf };
        const double F2[2] = { out->A[3] - c->fc, -c->fc };
        bad = first_nonpositive_v1(c, s3, t2, F2, 2);
    }
    if (!isnan(bad)) {
        snprintf(m, n, "velocity reversal: v1 reaches zero inside a sliding interval (after t = %.6g s; "
                 "tau = %.6g s, Tf = %.6g s)", bad, tau, out->Tf);
        return sd_fail(out, SD_INFEASIBLE);
    }
    if (out->compensation == SC_NONE && out->needs_compensation) {
        snprintf(m, n, "Eq. 44 violated: max |k (x2 - x1)| = %.6g N > fs = %g N on [tau, T3] = [%.6g, %g] s; "
                 "mass 1 will not stay stuck without compensation", out->spring_force_max, fs, tau, T3);
        return sd_fail(out, SD_EQ44_VIOLATED);
    }
    if (out->holding_force_max > fs) {
        snprintf(m, n, "%s compensation leaves a holding force of %.6g N > fs = %g N on [tau, T3] "
                 "(spring force range %.6g N, Ts = %g s)",
                 out->compensation == SC_CONSTANT_EQ69 ? "Eq. 69 constant" : "Eq. 68 sampled",
                 out->holding_force_max, fs, out->spring_force_range[1] - out->spring_force_range[0], out->Ts);
        return sd_fail(out, SD_COMPENSATION_INFEASIBLE);
    }
    out->message[0] = '\0';
    return sd_fail(out, SD_OK);
}

/* ----------------------------------------------------------------------------------------------- */
/* Public                                                                                           */
/* ----------------------------------------------------------------------------------------------- */
int stiction_design(const PulsePlant *p, double d, double T1, double T2, double T3, double T4,
                    double K_gain, StictionCompensation comp, double Ts, StictionDesign *out)
{
    return stiction_design_from(p, d, T1, T2, T3, T4, K_gain, comp, Ts, NULL, out);
}

int stiction_design_from(const PulsePlant *p, double d, double T1, double T2, double T3, double T4,
                         double K_gain, StictionCompensation comp, double Ts, const double x0[4],
                         StictionDesign *out)
{
    const double T[4] = { T1, T2, T3, T4 };
    if (out == NULL) {
        return SD_BAD_INPUT;
    }
    sd_clear(out, d, T, Ts);
    if (p == NULL) {
        snprintf(out->message, sizeof out->message, "plant pointer is NULL");
        return sd_fail(out, SD_BAD_INPUT);
    }
    out->plant = *p;
    {
        const int st = validate(p, d, out->T, K_gain, comp, Ts, out);
        if (st != SD_OK) {
            return sd_fail(out, st);
        }
    }
    if (x0 && !(isfinite(x0[0]) && isfinite(x0[1]) && isfinite(x0[2]) && isfinite(x0[3]) && x0[1] == 0.0)) {
        snprintf(out->message, sizeof out->message, "initial state x1 = %g m, v1 = %g m/s, x2 = %g m, v2 = %g m/s; "
                 "allowed finite with mass 1 at rest (v1 = 0)", x0[0], x0[1], x0[2], x0[3]);
        return sd_fail(out, SD_BAD_INPUT);
    }
    Ctx c;
    sd_context(p, d, T, x0, &c);
    out->psi_start = c.psi_i;
    out->v2_start = c.v2_i;

    Coast co = { 0.0, 0.0, 0.0, 0.0 };
    TauEval e;
    double tau = NAN, x1s = NAN;
    int converged = 0;
    if (sd_iterate(&c, K_gain, &co, &e, &tau, &x1s, &converged, out) != SD_OK) {
        return out->status;
    }
    out->message[0] = '\0';
    out->A[0] = e.A0, out->A[1] = e.A1, out->A[2] = e.A0 - e.A1, out->A[3] = co.A3;
    out->tau = tau, out->x1s = x1s, out->Tc = co.Tc, out->Tf = T4 + co.Tc;
    out->psi0 = e.psi0, out->dpsi0 = e.dpsi0, out->eta0 = co.eta0, out->deta0 = co.deta0;
    sd_stick_analysis(&c, comp, out);
    if (!converged) {
        snprintf(out->message, sizeof out->message,
                 "outer iteration Eq. 67 on x1s did not converge in %d steps (K = %g, x1s = %.9g m, "
                 "x1(tau) = %.9g m)", OUTER_MAX, K_gain, x1s, e.x1tau);
        return sd_fail(out, SD_NO_CONVERGENCE);
    }
    return sd_check(&c, out);
}

double stiction_stuck_psi(const StictionDesign *s, double t)
{
    const double ws = sqrt(s->plant.osc.k / s->plant.osc.m2);
    return stuck_psi(s->psi0, s->dpsi0, ws, t - s->tau);
}

double stiction_profile_u(const StictionDesign *s, double t)
{
    const double *T = s->T;
    if (isnan(t) || isnan(s->tau) || isnan(s->A[3])) {
        return NAN;
    }
    if (t < 0.0) {
        return 0.0;
    }
    if (t < T[0]) {
        return s->A[0];
    }
    if (t < T[1]) {
        return s->A[0] - s->A[1];
    }
    if (t < s->tau) {
        return s->A[0] - s->A[1] - s->A[2]; /* = 0 by Eq. 59 */
    }
    if (t < T[2]) {
        switch (s->compensation) {
        case SC_CONSTANT_EQ69:
            return s->u_const;
        case SC_SAMPLED_EQ68: {
            double tn = t;
            if (s->Ts > 0.0) {
                /* sample instants are t_n = tau + n Ts as computed in double; make n consistent with
                 * them when t is (numerically) at an instant */
                double n = floor((t - s->tau) / s->Ts);
                if (s->tau + (n + 1.0) * s->Ts <= t) {
                    n += 1.0;
                } else if (n > 0.0 && s->tau + n * s->Ts > t) {
                    n -= 1.0;
                }
                tn = s->tau + n * s->Ts;
            }
            return -s->plant.osc.k * stiction_stuck_psi(s, tn);
        }
        default:
            return 0.0;
        }
    }
    if (t < T[3]) {
        return s->A[3];
    }
    return 0.0;
}

double stiction_profile_next_switch(const StictionDesign *s, double t, double eps)
{
    const double *T = s->T;
    const double after = t + eps;
    if (isnan(after) || isnan(s->tau)) {
        return HUGE_VAL;
    }
    /* increasing: T2 < tau < T3; without compensation u is 0 on both sides of tau (Eq. 59): no switch there */
    const double fixed[5] = {T[0], T[1], s->compensation == SC_NONE ? T[1] : s->tau, T[2], T[3]};
    double next = HUGE_VAL;
    for (int i = 0; i < 5; ++i) {
        if (fixed[i] > after) {
            next = fixed[i];
            break;
        }
    }
    if (s->compensation == SC_SAMPLED_EQ68 && s->Ts > 0.0 && after >= s->tau && after < T[2]) {
        /* the first sample instant tau + n Ts (n >= 1, as computed in double) beyond `after` */
        double n = floor((after - s->tau) / s->Ts) + 1.0;
        while (n > 1.0 && s->tau + (n - 1.0) * s->Ts > after) {
            n -= 1.0;
        }
        while (s->tau + n * s->Ts <= after) {
            n += 1.0;
        }
        const double tn = s->tau + n * s->Ts;
        if (tn < next) {
            next = tn;
        }
    }
    return next;
}
