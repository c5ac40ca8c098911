/* Three-pulse pulse-amplitude design, Kim & Singh (2005) Sec. 3-5. See pulse_design.h.
 *
 * Notation: M = m1 + m2, r = m2/m1, omega from Eq. 8. Modal coordinates x = V z, z = [theta, q]
 * (Eq. 8): x1 = theta - r q, x2 = theta + q, i.e. theta = (m1 x1 + m2 x2)/M, q = m1 (x2 - x1)/M.
 * During forward sliding the net force on mass 1 is the friction-biased input of Eq. 11, a sum of
 * steps a_j H(t - tau_j) with (a_j, tau_j) = (A0 - fc, 0), (-A1, T1), (A2, T2), (-A3, T3), (fc, Tf),
 * and Eq. 7 gives theta'' = F/M, q'' + omega^2 q = -F/M.
 *
 * Corrections to the converted text of the paper (each re-derived from Eq. 7; see also the report
 * in tools/frictionfmu/analytic/kim_singh.py):
 *  - Eq. 6: the stiffness term is K x, not K x'.
 *  - Eq. 22-24 use the coast-local time t' = t - T3. Eq. 23 prints cos omega(1 - Tc); it is
 *    cos omega(t' - Tc). Eq. 24 prints q(3 Delta t), dq(3 Delta t); they are q(T3), dq(T3), and Eq. 24
 *    holds for t' <= Tc (the H(t' - Tc) term is omitted), which is all that Eq. 25 needs.
 *    Eq. 20, 21, 25 and 26 check out as printed.
 *  - Eq. 43 is incomplete: det(Eq. 26) = -4 sin(a1/2) sin(a2/2) sin((a1 - a2)/2) with
 *    a1 = omega (T3 - T1), a2 = omega (T3 - T2), so omega (T2 - T1) = 2 n pi is singular too (it
 *    coincides with omega (T3 - T2) = 2 n pi for the paper's equal pulse widths).
 *  - Eq. 37 gives only one of the two families of extremum times: sin(omega t + phi) = -C/D also has
 *    omega t + phi = pi - asin(-C/D) + 2 n pi; and phi of Eq. 38 needs the quadrant (atan2). We locate
 *    the extrema with acos over both branches, in every interval (0..T1, T1..T2, T2..T3, T3..Tf).
 *  - Sec. 5, after Eq. 41: v1 in the coast is fc g(Tf - t)/M, monotonically decreasing if
 *    m1/m2 >= 1 (Eq. 34), not "if m1/m2 < 1".
 *  - Sec. 5 claims A2 > 0 guarantees v1 > 0 on (T2, T3); that is not true in general for the flexible
 *    plant, so we check the true minimum of the closed form on every interval instead.
 *
 * Moves from an initial state (pulse_design_three_from, for successive application): mass 1 at rest,
 * psi0 = x2 - x1 and v2 given. Mass 1 slides forward throughout, so the plant stays linear and the free
 * response of the initial state superposes on Eq. 11's forced one (see PdInitial). A necessary condition
 * for any such move, whatever the input: while m2 x2'' = k (x1 - x2), the complex amplitude of mass 2 about
 * mass 1, z = (x2 - x1) + i x2'/omega_s with omega_s^2 = k/m2, obeys z' = -i omega_s z - x1', so
 * d|z|/dt >= -|x1'|: |z| falls at most as fast as mass 1 travels. Rest at Tf (z = 0) with v1 >= 0 thus
 * needs d >= |z(0)| = hypot(psi0, v2/omega_s). The design does not test this itself (its checks imply it);
 * the PulseSequencer quotes it when no move is feasible.
 */
#include "pulse_design.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define PD_TWO_PI 6.28318530717958647692
#define PD_SCAN_MAX_POINTS 20000.0 /* cap on the PD_ITER_SCAN grid in Tc */

/* ------------------------------------------------------------------------------------------------ */
/* messages                                                                                          */

static void pd_msg_append(char *buf, size_t cap, const char *fmt, ...)
{
    size_t len = strlen(buf);
    va_list ap;
    if (len + 1 >= cap) return;
    va_start(ap, fmt);
    vsnprintf(buf + len, cap - len, fmt, ap);
    va_end(ap);
}

static PulseStatus pd_fail(PulseDesign *out, PulseStatus st, const char *fmt, ...)
{
    va_list ap;
    out->status = st;
    va_start(ap, fmt);
    vsnprintf(out->message, sizeof out->message, fmt, ap);
    va_end(ap);
    return st;
}

const char *pulse_status_name(PulseStatus s)
{
    switch (s) {
    case PD_OK: return "PD_OK";
    case PD_BAD_INPUT: return "PD_BAD_INPUT";
    case PD_ILL_CONDITIONED: return "PD_ILL_CONDITIONED";
    case PD_NO_COAST_SOLUTION: return "PD_NO_COAST_SOLUTION";
    case PD_NO_CONVERGENCE: return "PD_NO_CONVERGENCE";
    case PD_A0_BELOW_STATIC: return "PD_A0_BELOW_STATIC";
    case PD_AMPLITUDE_ABOVE_MAX: return "PD_AMPLITUDE_ABOVE_MAX";
    case PD_VELOCITY_NOT_POSITIVE: return "PD_VELOCITY_NOT_POSITIVE";
    }
    return "PD_UNKNOWN";
}

PulseIterOptions pulse_default_options(void)
{
    PulseIterOptions o;
    o.max_iter = PULSE_DEFAULT_MAX_ITER;
    o.rel_tol = PULSE_DEFAULT_REL_TOL;
    o.method = PD_ITER_PAPER;
    return o;
}

/* Natural frequency of the flexible mode (Eq. 8). */
double pulse_omega(const PulsePlant *p)
{
    return sqrt(p->k * (p->m1 + p->m2) / (p->m1 * p->m2));
}

/* 1 - cos x without cancellation for small x. */
static double pd_one_minus_cos(double x)
{
    double s = sin(0.5 * x);
    return 2.0 * s * s;
}

/* ------------------------------------------------------------------------------------------------ */
/* input validation: physical ranges of the plant, the move and the switching times                 */

static int pd_positive_finite(double x) { return isfinite(x) && x > 0.0; }

static PulseStatus pd_validate(const PulsePlant *p, double d, double T1, double T2, double T3,
                            double cond_max, const PulseIterOptions *o, PulseDesign *out)
{
    const char *bad = "bad input: ";
    if (!pd_positive_finite(p->m1))
        return pd_fail(out, PD_BAD_INPUT, "%sm1 = %g kg, allowed 0 < m1 < inf", bad, p->m1);
    if (!pd_positive_finite(p->m2))
        return pd_fail(out, PD_BAD_INPUT, "%sm2 = %g kg, allowed 0 < m2 < inf", bad, p->m2);
    if (!pd_positive_finite(p->k))
        return pd_fail(out, PD_BAD_INPUT, "%sk = %g N/m, allowed 0 < k < inf", bad, p->k);
    if (!pd_positive_finite(p->fc))
        return pd_fail(out, PD_BAD_INPUT, "%sfc = %g N, allowed 0 < fc < inf", bad, p->fc);
    if (!(isfinite(p->fs) && p->fs >= p->fc))
        return pd_fail(out, PD_BAD_INPUT, "%sfs = %g N, allowed fc = %g N <= fs < inf", bad, p->fs, p->fc);
    if (!pd_positive_finite(p->u_max))
        return pd_fail(out, PD_BAD_INPUT, "%su_max = %g N, allowed 0 < u_max < inf", bad, p->u_max);
    if (!pd_positive_finite(d))
        return pd_fail(out, PD_BAD_INPUT, "%sd = %g m, allowed 0 < d < inf", bad, d);
    if (!(isfinite(T1) && isfinite(T2) && isfinite(T3) && 0.0 < T1 && T1 < T2 && T2 < T3))
        return pd_fail(out, PD_BAD_INPUT, "%sT1 = %g s, T2 = %g s, T3 = %g s, allowed 0 < T1 < T2 < T3 < inf",
                    bad, T1, T2, T3);
    if (!(cond_max >= 1.0)) /* also rejects NaN; INFINITY is allowed */
        return pd_fail(out, PD_BAD_INPUT, "%scond_max = %g, allowed 1 <= cond_max (INFINITY: no limit)", bad,
                    cond_max);
    if (o->max_iter < 1)
        return pd_fail(out, PD_BAD_INPUT, "%smax_iter = %d, allowed max_iter >= 1", bad, o->max_iter);
    if (!(pd_positive_finite(o->rel_tol) && o->rel_tol < 1.0))
        return pd_fail(out, PD_BAD_INPUT, "%srel_tol = %g, allowed 0 < rel_tol < 1", bad, o->rel_tol);
    if (o->method != PD_ITER_PAPER && o->method != PD_ITER_SECANT && o->method != PD_ITER_SCAN)
        return pd_fail(out, PD_BAD_INPUT,
                    "%smethod = %d, allowed PD_ITER_PAPER (0), PD_ITER_SECANT (1) or PD_ITER_SCAN (2)", bad,
                    (int)o->method);
    return PD_OK;
}

/* ------------------------------------------------------------------------------------------------ */
/* Eq. 26: constraint matrix, its conditioning and a pivoted 3x3 solve                              */

/* 2-norm condition number of a 3x3 matrix from the invariants of E^T E: the characteristic polynomial
 * lambda^3 - c2 lambda^2 + c1 lambda - c0 with c2 = |E|_F^2, c1 = sum of squared 2x2 minors
 * (Cauchy-Binet), c0 = det^2. The largest root by Newton from c2 (monotone: the cubic is convex right
 * of c2/3 <= lambda_max <= c2), the other two from their product c0/lambda_max and sum
 * (c1 - c0/lambda_max)/lambda_max, both free of cancellation. det is passed in exactly (closed form). */
static double pd_cond2_3x3(const double E[9], double det)
{
    double c2 = 0.0, c1 = 0.0, c0 = det * det, lam, prod, sum, disc, lam2, lam3;
    int i, j, k, l, it;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) c2 += E[3 * i + j] * E[3 * i + j];
    for (i = 0; i < 3; ++i)
        for (j = i + 1; j < 3; ++j)
            for (k = 0; k < 3; ++k)
                for (l = k + 1; l < 3; ++l) {
                    double m = E[3 * i + k] * E[3 * j + l] - E[3 * i + l] * E[3 * j + k];
                    c1 += m * m;
                }
    if (!(c0 > 0.0)) return INFINITY;
    lam = c2;
    for (it = 0; it < 200; ++it) {
        double pv = ((lam - c2) * lam + c1) * lam - c0;
        double dp = (3.0 * lam - 2.0 * c2) * lam + c1;
        double next;
        if (!(dp > 0.0) || !(pv > 0.0)) break;
        next = lam - pv / dp;
        if (!(next < lam)) break;
        lam = next;
    }
    prod = c0 / lam;
    sum = (c1 - prod) / lam;
    disc = sum * sum - 4.0 * prod;
    lam2 = 0.5 * (sum + sqrt(disc > 0.0 ? disc : 0.0));
    if (!(lam2 > 0.0)) return INFINITY;
    lam3 = prod / lam2;
    if (!(lam3 > 0.0)) return INFINITY;
    return sqrt(lam / lam3);
}

/* Gaussian elimination with partial pivoting; returns 0 on a zero pivot. */
static int pd_solve3(const double A_in[9], const double b_in[3], double x[3])
{
    double A[3][3], b[3];
    int i, j, c;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) A[i][j] = A_in[3 * i + j];
    memcpy(b, b_in, sizeof b);
    for (c = 0; c < 3; ++c) {
        int piv = c;
        for (i = c + 1; i < 3; ++i)
            if (fabs(A[i][c]) > fabs(A[piv][c])) piv = i;
        if (A[piv][c] == 0.0) return 0;
        if (piv != c) {
            for (j = 0; j < 3; ++j) {
                double t = A[c][j];
                A[c][j] = A[piv][j];
                A[piv][j] = t;
            }
            {
                double t = b[c];
                b[c] = b[piv];
                b[piv] = t;
            }
        }
        for (i = c + 1; i < 3; ++i) {
            double f = A[i][c] / A[c][c];
            for (j = c; j < 3; ++j) A[i][j] -= f * A[c][j];
            b[i] -= f * b[c];
        }
    }
    for (i = 2; i >= 0; --i) {
        double s = b[i];
        for (j = i + 1; j < 3; ++j) s -= A[i][j] * x[j];
        x[i] = s / A[i][i];
    }
    return 1;
}

/* Initial state of a move that does not start at rest (pulse_design_three_from), in modal coordinates
 * relative to x1(0): mass 1 at rest, psi0 = x2(0) - x1(0), v20 = v2(0), so
 * theta(0) = m2 psi0/M, theta'(0) = m2 v20/M, q(0) = m1 psi0/M, q'(0) = m1 v20/M. */
typedef struct {
    double psi0, v20;
    double th0, dth0, q0, dq0;
} PdInitial;

/* Constants of the Sec. 4 iteration for one plant, move and set of switching times. */
typedef struct {
    double w, M, fc, d, T1, T2, T3;
    double E[9];    /* Eq. 26 left-hand side, row-major */
    double a[3];    /* E^-1 [-1, -cos w T3, -sin w T3]: A1..A3 per unit A0 */
    const PdInitial *x0; /* NULL: the paper's rest start */
    double qf3, dqf3;    /* free flexible response of x0 at T3: q0 cos wT3 + dq0 sin(wT3)/w and its rate */
} PdSec4;

/* The linear part of one pass of Sec. 4 for a trial coast time Tc: the flexible state at T3 demanded by
 * Eq. 25 (q3, dq3), A1..A3 = a A0 + b from Eq. 26, and theta(T3) = al A0 + be, dtheta(T3) = ga A0 + de
 * (Eq. 17-18, with the free response of the initial state if there is one). Returns 0 on a zero pivot. */
static int pd_sec4_linear(const PdSec4 *s, double Tc_old, double b[3], double *al, double *be, double *ga,
                          double *de, double *q3, double *dq3)
{
    const double w = s->w, M = s->M, fc = s->fc;
    const double L1 = s->T3 - s->T1, L2 = s->T3 - s->T2, T3 = s->T3;
    double rhs[3];

    /* Eq. 25 */
    *q3 = fc * pd_one_minus_cos(w * Tc_old) / (w * w * M);
    *dq3 = -fc * sin(w * Tc_old) / (w * M);
    /* Eq. 26 right-hand side without the A0 column:
     * [0, fc cos wT3 - fc + w^2 M q3, fc sin wT3 - w M dq3] */
    rhs[0] = 0.0;
    rhs[1] = fc * (pd_one_minus_cos(w * Tc_old) - pd_one_minus_cos(w * T3));
    rhs[2] = fc * (sin(w * T3) + sin(w * Tc_old));
    if (s->x0) {
        /* not at rest: the forced response must supply Eq. 25's state minus the free one at T3 */
        rhs[1] -= w * w * M * s->qf3;
        rhs[2] += w * M * s->dqf3;
    }
    if (!pd_solve3(s->E, rhs, b)) return 0;

    /* Eq. 17-18 with A_i = a_i A0 + b_i */
    *al = (T3 * T3 - s->a[0] * L1 * L1 + s->a[1] * L2 * L2) / (2.0 * M);
    *be = (-b[0] * L1 * L1 + b[1] * L2 * L2 - fc * T3 * T3) / (2.0 * M);
    *ga = (T3 - s->a[0] * L1 + s->a[1] * L2) / M;
    *de = (-b[0] * L1 + b[1] * L2 - fc * T3) / M;
    if (s->x0) { /* free rigid motion theta(0) + theta'(0) t */
        *be += s->x0->th0 + s->x0->dth0 * T3;
        *de += s->x0->dth0;
    }
    return 1;
}

/* One pass of the paper's iteration (Sec. 4) from the current coast time Tc_old:
 * flexible state at T3 demanded by Eq. 25, A1..A3 = a A0 + b from Eq. 26, A0 from the quadratic
 * Eq. 16 (with theta(T3), dtheta(T3) of Eq. 17-18), and the new coast time from Eq. 19,
 * Tc = M dtheta(T3)/fc. Tc_old = 0 is the paper's start q(T3) = dq(T3) = 0.
 * Of the roots of Eq. 16 only those with dtheta(T3) > 0 (a forward coast) are admissible; if both
 * are, the one with the shorter coast is taken (the paper's objective, minimum Tc).
 * Returns 0 if Eq. 16 has no admissible root. */
static int pd_sec4_step(const PdSec4 *s, double Tc_old, double A[4], double *Tc_new, double *q3, double *dq3)
{
    const double M = s->M, fc = s->fc;
    double b[3], al, be, ga, de, qa, qb, qc, A0 = 0.0, best_v = INFINITY;
    int found = 0;

    if (!pd_sec4_linear(s, Tc_old, b, &al, &be, &ga, &de, q3, dq3)) return 0;

    /* Eq. 16: al A0 + be + M (ga A0 + de)^2 / (2 fc) = d */
    qa = M * ga * ga / (2.0 * fc);
    qb = al + M * ga * de / fc;
    qc = be + M * de * de / (2.0 * fc) - s->d;
    {
        double roots[2];
        int nr = 0, i;
        if (qa == 0.0) {
            if (qb != 0.0) roots[nr++] = -qc / qb;
        } else {
            double disc = qb * qb - 4.0 * qa * qc;
            if (disc >= 0.0) {
                double qq = -0.5 * (qb + copysign(sqrt(disc), qb));
                roots[nr++] = qq / qa;
                if (qq != 0.0) roots[nr++] = qc / qq;
            }
        }
        for (i = 0; i < nr; ++i) {
            double v = ga * roots[i] + de;
            if (isfinite(v) && v > 0.0 && v < best_v) {
                best_v = v;
                A0 = roots[i];
                found = 1;
            }
        }
    }
    if (!found) return 0;
    A[0] = A0;
    A[1] = s->a[0] * A0 + b[0];
    A[2] = s->a[1] * A0 + b[1];
    A[3] = s->a[2] * A0 + b[2];
    /* Eq. 19: Tf = T3 + M dtheta(T3)/fc (= (A1 T1 - A2 T2 + A3 T3)/fc by Eq. 13 from rest; plus
     * M theta'(0)/fc from an initial state) */
    *Tc_new = M * best_v / fc;
    return 1;
}

/* Direct form of the same equations for a trial coast time Tc (PD_ITER_SCAN): Eq. 19 read as
 * dtheta(T3) = fc Tc/M is linear in A0, A0 = (fc Tc/M - de)/ga, and Eq. 16 leaves the scalar residual
 * R(Tc) = theta(T3) + fc Tc^2/(2M) - d, continuous in Tc; its roots are the fixed points of the paper's
 * map (Phi(Tc) = Tc). Returns 0 where the linear solve fails or ga = 0. */
static int pd_sec4_residual(const PdSec4 *s, double Tc, double A[4], double *R, double *q3, double *dq3)
{
    const double M = s->M, fc = s->fc;
    double b[3], al, be, ga, de, A0;
    if (!pd_sec4_linear(s, Tc, b, &al, &be, &ga, &de, q3, dq3) || ga == 0.0) return 0;
    A0 = (fc * Tc / M - de) / ga;
    *R = al * A0 + be + fc * Tc * Tc / (2.0 * M) - s->d;
    A[0] = A0;
    A[1] = s->a[0] * A0 + b[0];
    A[2] = s->a[1] * A0 + b[1];
    A[3] = s->a[2] * A0 + b[2];
    return isfinite(*R);
}

/* ------------------------------------------------------------------------------------------------ */
/* closed-form response and the velocity bound (Eq. 28-41)                                          */

typedef struct {
    double a[5], tau[5]; /* steps of the friction-biased input, Eq. 11 */
    int free;            /* the move starts from an initial state: add its free response */
    double vf_c, vf_s;   /* free mass-1 velocity vf_c (1 - cos w t) + vf_s sin w t [m/s] with
                            vf_c = m2 v2(0)/M, vf_s = m2 omega psi0/M (mass 1 at rest at 0) */
} PdSteps;

static void pd_make_steps(const double A[4], double fc, double T1, double T2, double T3, double Tf, PdSteps *s)
{
    s->free = 0;
    s->vf_c = s->vf_s = 0.0;
    s->a[0] = A[0] - fc; s->tau[0] = 0.0;
    s->a[1] = -A[1];     s->tau[1] = T1;
    s->a[2] = A[2];      s->tau[2] = T2;
    s->a[3] = -A[3];     s->tau[3] = T3;
    s->a[4] = fc;        s->tau[4] = Tf;
}

/* Mass-1 velocity, Eq. 28: v1 = (1/M) sum_j a_j g(t - tau_j), g(t) = t + r sin(w t)/w (Eq. 29),
 * plus the free response of the initial state, v1f = theta'(0) - r q_free'(t). */
static double pd_velocity1(const PdSteps *s, double M, double r, double w, double t)
{
    double v = 0.0;
    int j;
    for (j = 0; j < 5; ++j) {
        double dt = t - s->tau[j];
        if (dt <= 0.0) break;
        v += s->a[j] * (dt + r * sin(w * dt) / w);
    }
    if (s->free && t > 0.0) return v / M + s->vf_c * pd_one_minus_cos(w * t) + s->vf_s * sin(w * t);
    return v / M;
}

/* Least mass-1 velocity over the interior candidates of (0, Tf): the switching times T1, T2, T3 and
 * every stationary point of the closed form. On interval [ta, tb] with steps 0..n active,
 * M x1'' = P + r sum_j a_j cos w(t - tau_j) = P + r R cos(w s + psi), s = t - ta (generalises Eq. 36),
 * zero at w s = +-acos(-P/(r R)) - psi + 2 n pi (both families; cf. Eq. 37).
 * Between consecutive candidates v1 is monotone and v1(0+) > 0 iff A0 > fc, v1(Tf-) > 0 always, so
 * v1 > 0 on (0, Tf) iff A0 > fc and the returned minimum is > 0.
 * From an initial state the free acceleration M v1f' = M w [vf_s cos w t + vf_c sin w t] is one more
 * sinusoid of frequency w (no constant part: the free momentum is constant), folded into R and psi, so the
 * extrema stay exact; v1(0+) > 0 iff A0 + k (x2 - x1)(0) > fc, and the coast (hence v1(Tf-) > 0) is the
 * same as from rest because the state at T3 is Eq. 25's. */
static void pd_velocity_minimum(const PdSteps *s, double M, double r, double w, double *vmin, double *tmin)
{
    int iv, j;
    *vmin = INFINITY;
    *tmin = NAN;
    for (iv = 1; iv <= 3; ++iv) { /* T1, T2, T3 */
        double v = pd_velocity1(s, M, r, w, s->tau[iv]);
        if (v < *vmin) { *vmin = v; *tmin = s->tau[iv]; }
    }
    for (iv = 0; iv < 4; ++iv) {
        const double ta = s->tau[iv], tb = s->tau[iv + 1], L = tb - ta;
        double P = 0.0, Cc = 0.0, Cs = 0.0, R, rho, base[2];
        int br;
        if (!(L > 0.0)) continue;
        for (j = 0; j <= iv; ++j) {
            P += s->a[j];
            Cc += s->a[j] * cos(w * (ta - s->tau[j]));
            Cs += s->a[j] * sin(w * (ta - s->tau[j]));
        }
        if (s->free) {
            const double f = M * w / r;
            Cc += f * (s->vf_s * cos(w * ta) + s->vf_c * sin(w * ta));
            Cs += f * (s->vf_s * sin(w * ta) - s->vf_c * cos(w * ta));
        }
        R = hypot(Cc, Cs);
        if (!(r * R > 0.0)) continue;
        rho = -P / (r * R);
        if (rho < -1.0 || rho > 1.0) continue;
        base[0] = acos(rho) - atan2(Cs, Cc);
        base[1] = -acos(rho) - atan2(Cs, Cc);
        /* On the interval v1 = c0 + (P/M) s + (periodic part of period 2 pi/w), so along one family the
         * values at successive stationary points change by the constant P/M 2 pi/w: the least is the first
         * or the last. Only those two (and their neighbours, in case rounding puts an end point outside
         * (0, L)) are evaluated, which bounds the work for any coast length. */
        for (br = 0; br < 2; ++br) {
            double nlo = ceil(-base[br] / PD_TWO_PI), nhi = floor((w * L - base[br]) / PD_TWO_PI), cand[4];
            int c;
            cand[0] = nlo;
            cand[1] = nlo + 1.0;
            cand[2] = nhi - 1.0;
            cand[3] = nhi;
            for (c = 0; c < 4; ++c) {
                double n = cand[c], sx = (base[br] + PD_TWO_PI * n) / w, t, v;
                if (!(n >= nlo && n <= nhi) || (c >= 2 && cand[c] <= cand[1])) continue;
                if (!(sx > 0.0 && sx < L)) continue;
                t = ta + sx;
                v = pd_velocity1(s, M, r, w, t);
                if (v < *vmin) { *vmin = v; *tmin = t; }
            }
        }
    }
}

void pulse_response(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                    double t, double x[4])
{
    const double M = p->m1 + p->m2, r = p->m2 / p->m1, w = pulse_omega(p);
    double th = 0.0, dth = 0.0, q = 0.0, dq = 0.0;
    PdSteps s;
    int j;
    pd_make_steps(dsg->A, p->fc, T1, T2, T3, dsg->Tf, &s);
    for (j = 0; j < 5; ++j) { /* Eq. 7, superposition of step responses */
        double dt = t - s.tau[j];
        if (!(dt > 0.0)) break;
        th += s.a[j] * dt * dt / (2.0 * M);
        dth += s.a[j] * dt / M;
        q -= s.a[j] * pd_one_minus_cos(w * dt) / (w * w * M);
        dq -= s.a[j] * sin(w * dt) / (w * M);
    }
    x[0] = th - r * q; /* x = V z, Eq. 8 */
    x[1] = dth - r * dq;
    x[2] = th + q;
    x[3] = dth + dq;
}

void pulse_response_from(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                         const double x0[4], double t, double x[4])
{
    const double M = p->m1 + p->m2, w = pulse_omega(p);
    const double psi0 = x0[2] - x0[0], v20 = x0[3];
    double th, dth, q, dq, c, sn;
    pulse_response(p, dsg, T1, T2, T3, t, x); /* forced part, from rest */
    if (!(t > 0.0)) t = 0.0;
    /* free part of the initial state, in modal coordinates relative to x1(0) (Eq. 7-8) */
    c = cos(w * t);
    sn = sin(w * t);
    th = (p->m2 * psi0 + p->m2 * v20 * t) / M;
    dth = p->m2 * v20 / M;
    q = p->m1 * (psi0 * c + v20 * sn / w) / M;
    dq = p->m1 * (-psi0 * w * sn + v20 * c) / M;
    x[0] += x0[0] + th - p->m2 / p->m1 * q;
    x[1] += dth - p->m2 / p->m1 * dq;
    x[2] += x0[0] + th + q;
    x[3] += dth + dq;
}

double pulse_profile_u(const PulseDesign *dsg, double T1, double T2, double T3, double t)
{
    if (t < 0.0 || t >= T3) return 0.0;
    if (t < T1) return dsg->A[0];
    if (t < T2) return dsg->A[0] - dsg->A[1];
    return dsg->A[0] - dsg->A[1] + dsg->A[2];
}

double pulse_profile_next_switch(double T1, double T2, double T3, double t, double eps)
{
    const double after = t + eps;
    if (T1 > after) return T1;
    if (T2 > after) return T2;
    if (T3 > after) return T3;
    return HUGE_VAL;
}

/* ------------------------------------------------------------------------------------------------ */
/* the design                                                                                        */

static void pd_clear_design(PulseDesign *out)
{
    int i;
    for (i = 0; i < 4; ++i) out->A[i] = NAN;
    out->Tc = out->Tf = out->cond = out->det = NAN;
    out->q_T3 = out->dq_T3 = out->v1_min = out->t_v1_min = out->contraction = NAN;
    out->iterations = 0;
    out->status = PD_OK;
    out->message[0] = '\0';
}

/* Sec. 5 bounds of a converged design (out->A, Tc, Tf filled): Eq. 27 (breakaway at t = 0, peak
 * input) and Eq. 28-41 (v1 > 0 on (0, Tf), exact minimum); sets out->status and out->message. */
static PulseStatus pd_bounds(const PulsePlant *p, const PdSec4 *sc, PulseDesign *out)
{
    const PdInitial *x0 = sc->x0;
    const double *A = out->A;
    const double M = sc->M, r = p->m2 / p->m1;
    const double lev[3] = {A[0], A[0] - A[1], A[0] - A[1] + A[2]};
    const char *span[3] = {"[0,T1)", "[T1,T2)", "[T2,T3)"};
    /* spring force on mass 1 at the start: 0 from rest, k (x2 - x1)(0) from an initial state */
    const double f0 = x0 ? p->k * x0->psi0 : 0.0;
    PdSteps stp;
    int i, imax = 0;
    pd_make_steps(A, p->fc, sc->T1, sc->T2, sc->T3, out->Tf, &stp);
    if (x0) {
        stp.free = 1;
        stp.vf_c = p->m2 * x0->v20 / M;
        stp.vf_s = p->m2 * sc->w * x0->psi0 / M;
    }
    pd_velocity_minimum(&stp, M, r, sc->w, &out->v1_min, &out->t_v1_min);
    for (i = 1; i < 3; ++i)
        if (fabs(lev[i]) > fabs(lev[imax])) imax = i;
    out->status = PD_OK;
    out->message[0] = '\0';
    if (!x0 && !(A[0] > p->fs)) {
        out->status = PD_A0_BELOW_STATIC;
        pd_msg_append(out->message, sizeof out->message, "Eq. 27: A0 = %.6g N <= fs = %.6g N; ", A[0], p->fs);
    }
    if (x0 && !(A[0] + f0 > p->fs)) { /* Eq. 3-4 at t = 0: u_s = A0 + k (x2 - x1) must exceed fs */
        out->status = PD_A0_BELOW_STATIC;
        pd_msg_append(out->message, sizeof out->message,
                      "Eq. 27 (breakaway at t = 0, Eq. 3-4): A0 + k (x2 - x1) = %.6g N + %.6g N <= fs = %.6g N; ",
                      A[0], f0, p->fs);
    }
    if (!(fabs(lev[imax]) <= p->u_max)) {
        if (out->status == PD_OK) out->status = PD_AMPLITUDE_ABOVE_MAX;
        pd_msg_append(out->message, sizeof out->message, "Eq. 27: |u| = %.6g N on %s > u_max = %.6g N; ",
                   fabs(lev[imax]), span[imax], p->u_max);
    }
    if (!(out->v1_min > 0.0) || !(A[0] + f0 > p->fc)) {
        if (out->status == PD_OK) out->status = PD_VELOCITY_NOT_POSITIVE;
        if (!x0)
            pd_msg_append(out->message, sizeof out->message,
                          "Eq. 28-41: mass-1 velocity v1 = %.4g m/s <= 0 at t = %.6g s (A0 = %.6g N, fc = %.6g N); ",
                          out->v1_min, out->t_v1_min, A[0], p->fc);
        else
            pd_msg_append(out->message, sizeof out->message,
                          "Eq. 28-41: mass-1 velocity v1 = %.4g m/s <= 0 at t = %.6g s (A0 + k (x2 - x1)(0) = "
                          "%.6g N, fc = %.6g N); ", out->v1_min, out->t_v1_min, A[0] + f0, p->fc);
    }
    if (out->status == PD_OK)
        pd_msg_append(out->message, sizeof out->message, "ok: %d iterations, Tf = %.9g s, v1_min = %.4g m/s",
                   out->iterations, out->Tf, out->v1_min);
    return out->status;
}

/* PD_ITER_SCAN: every root of R(Tc) (pd_sec4_residual) with 0 < Tc <= Tc_max, least Tc first, the first
 * that satisfies Sec. 5 taken (the paper's objective, Sec. 4: least coast time). Tc_max covers every
 * design within u_max, M dtheta(T3) <= M theta'(0) + (u_max - fc) T3, and twice the pure-coast time.
 * Grid: 48 geometric points up to h, then steps h = min(pi/(8 omega), Tc_max/64) (16 per flexible
 * period, capped at PD_SCAN_MAX_POINTS); each sign change is refined by bisection to adjacent doubles.
 * Roots closer together than the grid step may be missed. out->iterations counts the residual evaluations. */
static PulseStatus pd_scan(const PulsePlant *p, const PdSec4 *sc, const PulseIterOptions *o, PulseDesign *out)
{
    const double M = sc->M, fc = sc->fc, w = sc->w, T3 = sc->T3;
    const double th0 = sc->x0 ? sc->x0->th0 : 0.0, dth0 = sc->x0 ? sc->x0->dth0 : 0.0;
    const double tc_amp = (M * dth0 + (p->u_max - fc) * T3) / fc;
    const double tc_coast = 2.0 * sqrt(2.0 * M * (sc->d + fabs(th0)) / fc);
    const double tc_max = (tc_amp > tc_coast ? tc_amp : tc_coast) + 2.0 * PD_TWO_PI / w;
    if (!isfinite(tc_max))
        return pd_fail(out, PD_BAD_INPUT, "bad input: no finite coast-time window for the scan (d = %g m, "
                       "theta(0) = %g m, theta'(0) = %g m/s)", sc->d, th0, dth0);
    /* 16 points per flexible period, at most PD_SCAN_MAX_POINTS (a coarser grid only for absurd states) */
    const double h = fmax(fmin(PD_TWO_PI / (16.0 * w), tc_max / 64.0), tc_max / PD_SCAN_MAX_POINTS);
    const int n_geo = 48, n_lin = (int)ceil(tc_max / h);
    PulseDesign first, trial;
    double A[4], q3, dq3, t_prev = 0.0, R_prev = NAN;
    int i, evals = 0, roots = 0, have_first = 0;
    (void)o;
    for (i = 0; i <= n_geo + n_lin; ++i) {
        double t = i < n_geo ? h * pow(1e-9 * T3 / h, (double)(n_geo - i) / n_geo) : h * (i - n_geo + 1);
        double R;
        ++evals;
        if (!pd_sec4_residual(sc, t, A, &R, &q3, &dq3)) { R_prev = NAN; t_prev = t; continue; }
        if (isfinite(R_prev) && (R_prev < 0.0) != (R < 0.0)) {
            /* bisection on [t_prev, t] to adjacent doubles */
            double lo = t_prev, hi = t, Rlo = R_prev, Rr, tr;
            int k;
            for (k = 0; k < 200; ++k) {
                double mid = 0.5 * (lo + hi), Rm;
                if (!(mid > lo && mid < hi)) break;
                ++evals;
                if (!pd_sec4_residual(sc, mid, A, &Rm, &q3, &dq3)) break;
                if ((Rm < 0.0) == (Rlo < 0.0)) { lo = mid; Rlo = Rm; } else hi = mid;
            }
            tr = fabs(Rlo) <= fabs(R) ? lo : hi;
            if (pd_sec4_residual(sc, tr, A, &Rr, &q3, &dq3)) {
                ++roots;
                trial = *out;
                memcpy(trial.A, A, sizeof A);
                trial.Tc = tr;
                trial.Tf = T3 + tr;
                trial.q_T3 = q3;
                trial.dq_T3 = dq3;
                trial.iterations = evals;
                if (pd_bounds(p, sc, &trial) == PD_OK) {
                    *out = trial;
                    out->message[0] = '\0';
                    pd_msg_append(out->message, sizeof out->message,
                                  "ok: scan, root %d in Tc, %d residual evaluations, Tf = %.9g s, v1_min = %.4g m/s",
                                  roots, evals, out->Tf, out->v1_min);
                    return PD_OK;
                }
                if (!have_first) { first = trial; have_first = 1; }
            }
        }
        t_prev = t;
        R_prev = R;
    }
    if (!have_first)
        return pd_fail(out, PD_NO_COAST_SOLUTION,
                       "Eq. 16: no coast time 0 < Tc <= %.4g s solves the direct Sec. 4 equations (scan, %d residual "
                       "evaluations, d = %g m); Eq. 26 cond = %.4g", tc_max, evals, sc->d, out->cond);
    *out = first;
    out->iterations = evals;
    {
        char why[256];
        memcpy(why, first.message, sizeof why);
        out->message[0] = '\0';
        pd_msg_append(out->message, sizeof out->message, "scan: none of %d designs with Tc <= %.3g s is feasible; "
                      "least Tc = %.6g s: %s", roots, tc_max, first.Tc, why);
    }
    return out->status;
}

static PulseStatus pd_design(const PulsePlant *p, double d, double T1, double T2, double T3, double cond_max,
                             const PdInitial *x0, const PulseIterOptions *opt, PulseDesign *out);

PulseStatus pulse_design_three(const PulsePlant *p, double d, double T1, double T2, double T3,
                               double cond_max, PulseDesign *out)
{
    return pulse_design_three_opts(p, d, T1, T2, T3, cond_max, NULL, out);
}

PulseStatus pulse_design_three_opts(const PulsePlant *p, double d, double T1, double T2, double T3,
                                    double cond_max, const PulseIterOptions *opt, PulseDesign *out)
{
    return pd_design(p, d, T1, T2, T3, cond_max, NULL, opt, out);
}

PulseStatus pulse_design_three_from(const PulsePlant *p, double d, double T1, double T2, double T3,
                                    double cond_max, const double x0[4], const PulseIterOptions *opt,
                                    PulseDesign *out)
{
    PdInitial ini;
    if (!out) return PD_BAD_INPUT;
    if (!x0) return pd_design(p, d, T1, T2, T3, cond_max, NULL, opt, out);
    if (!(isfinite(x0[0]) && isfinite(x0[1]) && isfinite(x0[2]) && isfinite(x0[3]) && x0[1] == 0.0)) {
        pd_clear_design(out);
        return pd_fail(out, PD_BAD_INPUT,
                       "bad input: initial state x1 = %g m, v1 = %g m/s, x2 = %g m, v2 = %g m/s; allowed finite "
                       "with mass 1 at rest (v1 = 0)", x0[0], x0[1], x0[2], x0[3]);
    }
    if (!p) return pd_design(p, d, T1, T2, T3, cond_max, NULL, opt, out); /* reports the NULL plant */
    ini.psi0 = x0[2] - x0[0];
    ini.v20 = x0[3];
    {
        const double M = p->m1 + p->m2;
        ini.th0 = p->m2 * ini.psi0 / M;
        ini.dth0 = p->m2 * ini.v20 / M;
        ini.q0 = p->m1 * ini.psi0 / M;
        ini.dq0 = p->m1 * ini.v20 / M;
    }
    return pd_design(p, d, T1, T2, T3, cond_max, &ini, opt, out);
}

/* The design of pulse_design_three_opts (x0 = NULL: the paper's rest start) and of
 * pulse_design_three_from (x0: mass 1 at rest, mass 2 displaced and moving). */
static PulseStatus pd_design(const PulsePlant *p, double d, double T1, double T2, double T3, double cond_max,
                             const PdInitial *x0, const PulseIterOptions *opt, PulseDesign *out)
{
    PulseIterOptions o = opt ? *opt : pulse_default_options();
    PdSec4 s;
    double a1, a2, b0[3], A[4] = {0.0, 0.0, 0.0, 0.0}, q3 = 0.0, dq3 = 0.0, Tc = 0.0, Tc_new = 0.0;
    double dprev = NAN, step = NAN, contraction = NAN, floor_tol;
    int it = 0, converged = 0, failed_at = 0;
    PulseStatus st;

    if (!out) return PD_BAD_INPUT;
    pd_clear_design(out);
    if (!p) return pd_fail(out, PD_BAD_INPUT, "bad input: plant is NULL");
    st = pd_validate(p, d, T1, T2, T3, cond_max, &o, out);
    if (st != PD_OK) return st;

    s.w = pulse_omega(p);
    s.M = p->m1 + p->m2;
    s.fc = p->fc;
    s.d = d;
    s.T1 = T1;
    s.T2 = T2;
    s.T3 = T3;
    s.x0 = x0;
    s.qf3 = s.dqf3 = 0.0;
    if (x0) {
        const double c3 = cos(s.w * T3), s3 = sin(s.w * T3);
        s.qf3 = x0->q0 * c3 + x0->dq0 * s3 / s.w;
        s.dqf3 = -x0->q0 * s.w * s3 + x0->dq0 * c3;
    }
    a1 = s.w * (T3 - T1);
    a2 = s.w * (T3 - T2);
    s.E[0] = -1.0;     s.E[1] = 1.0;     s.E[2] = -1.0;
    s.E[3] = -cos(a1); s.E[4] = cos(a2); s.E[5] = -1.0;
    s.E[6] = -sin(a1); s.E[7] = sin(a2); s.E[8] = 0.0;

    /* Eq. 43 (completed): the determinant in closed form, exact to rounding near the singularity */
    out->det = -4.0 * sin(0.5 * a1) * sin(0.5 * a2) * sin(0.5 * (a1 - a2));
    out->cond = pd_cond2_3x3(s.E, out->det);
    if (!(out->cond <= cond_max) || !isfinite(out->cond))
        return pd_fail(out, PD_ILL_CONDITIONED,
                    "Eq. 26 matrix ill-conditioned (Eq. 43): cond = %.4g > cond_max = %.4g; singular when "
                    "omega(T3-T1), omega(T3-T2) or omega(T2-T1) = 2n pi; here /2pi = %.5f, %.5f, %.5f",
                    out->cond, cond_max, a1 / PD_TWO_PI, a2 / PD_TWO_PI, (a1 - a2) / PD_TWO_PI);

    b0[0] = -1.0;
    b0[1] = -cos(s.w * T3);
    b0[2] = -sin(s.w * T3);
    if (!pd_solve3(s.E, b0, s.a))
        return pd_fail(out, PD_ILL_CONDITIONED, "Eq. 26 matrix singular (Eq. 43): zero pivot, cond = %.4g",
                    out->cond);

    /* Sec. 4 iteration on the coast time, started from q(T3) = dq(T3) = 0, i.e. Tc = 0.
     * Converged when |Tc_new - Tc_old| <= rel_tol Tf, or when the corrections have stopped shrinking
     * at the round-off floor of the map (|dTc| <= floor_tol Tf; Eq. 26 solves lose about cond eps). */
    floor_tol = 1e3 * DBL_EPSILON * (out->cond > 1.0 ? out->cond : 1.0);
    if (o.method == PD_ITER_SCAN) return pd_scan(p, &s, &o, out);
    if (o.method == PD_ITER_PAPER) {
        /* the paper's fixed point: Tc <- Phi(Tc) */
        for (it = 1; it <= o.max_iter; ++it) {
            if (!pd_sec4_step(&s, Tc, A, &Tc_new, &q3, &dq3)) { failed_at = it; break; }
            step = Tc_new - Tc;
            if (it > 1 && fabs(dprev) > 1e-9 * (T3 + Tc_new)) contraction = step / dprev; /* ~ Phi'(Tc) */
            if (fabs(step) <= o.rel_tol * (T3 + Tc_new) ||
                (it > 2 && fabs(step) <= floor_tol * (T3 + Tc_new) && fabs(step) >= fabs(dprev))) {
                converged = 1;
                break;
            }
            dprev = step;
            Tc = Tc_new;
        }
    } else {
        /* the same map, accelerated: two plain steps, then secant steps on F(Tc) = Phi(Tc) - Tc */
        double x_prev = 0.0, F_prev = 0.0;
        for (it = 1; it <= o.max_iter; ++it) {
            double F, next;
            if (!pd_sec4_step(&s, Tc, A, &Tc_new, &q3, &dq3)) { failed_at = it; break; }
            F = Tc_new - Tc;
            step = F;
            if (it > 1 && fabs(Tc - x_prev) > 1e-9 * (T3 + Tc_new)) /* ~ Phi'(Tc) */
                contraction = 1.0 + (F - F_prev) / (Tc - x_prev);
            if (fabs(F) <= o.rel_tol * (T3 + Tc_new) ||
                (it > 3 && fabs(F) <= floor_tol * (T3 + Tc_new) && fabs(F) >= fabs(F_prev))) {
                converged = 1;
                break;
            }
            if (it <= 2) {
                next = Tc_new;
            } else {
                if (F == F_prev) { it = o.max_iter + 1; break; } /* stalled */
                next = Tc - F * (Tc - x_prev) / (F - F_prev);
                if (!(next > 0.0)) next = 0.5 * Tc;
            }
            x_prev = Tc;
            F_prev = F;
            Tc = next;
        }
    }
    out->iterations = it > o.max_iter ? o.max_iter : it;
    out->contraction = contraction;

    if (!converged) {
        if (failed_at > 0)
            return pd_fail(out, PD_NO_COAST_SOLUTION,
                        "Eq. 16: no real root with dtheta(T3) > 0 at iteration %d (Tc = %.6g s, d = %g m): Sec. 4 "
                        "iteration diverging, contraction %.3g; Eq. 26 cond = %.4g, Eq. 43: omega(T3-T1)/2pi = %.4f",
                        failed_at, Tc, d, contraction, out->cond, a1 / PD_TWO_PI);
        return pd_fail(out, PD_NO_CONVERGENCE,
                    "Sec. 4 iteration not converged in %d iterations: |dTc| = %.3g s, contraction %.4g "
                    "(-1: period-2 cycle); Eq. 26 cond = %.4g, Eq. 43: omega(T3-T1)/2pi = %.4f, omega(T3-T2)/2pi = %.4f",
                    out->iterations, fabs(step), contraction, out->cond, a1 / PD_TWO_PI, a2 / PD_TWO_PI);
    }

    memcpy(out->A, A, sizeof A);
    out->Tc = Tc_new;
    out->Tf = T3 + Tc_new;
    out->q_T3 = q3;
    out->dq_T3 = dq3;

    return pd_bounds(p, &s, out);
}
