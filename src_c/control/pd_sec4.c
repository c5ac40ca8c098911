/* Three-pulse design: the Sec. 4 equations (Eq. 25, 26, 16-19) and the paper's iteration (Kim & Singh 2005); see pd_internal.h and pulse_design.h. */
#include "pd_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* The linear part of one pass of Sec. 4 for a trial coast time Tc: the flexible state at T3 demanded by
 * Eq. 25 (q3, dq3), A1..A3 = a A0 + b from Eq. 26, and theta(T3) = al A0 + be, dtheta(T3) = ga A0 + de
 * (Eq. 17-18, with the free response of the initial state if there is one). Returns 0 on a zero pivot. */
int pd_sec4_linear(const PdSec4 *s, double Tc_old, double b[3], double *al, double *be, double *ga,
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
int pd_sec4_step(const PdSec4 *s, double Tc_old, double A[4], double *Tc_new, double *q3, double *dq3)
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
int pd_sec4_residual(const PdSec4 *s, double Tc, double A[4], double *R, double *q3, double *dq3)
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


/* Phase 3 of a design: the coast time by the paper's iteration (Sec. 4), Tc <- Phi(Tc) from Tc = 0, plain
 * (PD_ITER_PAPER) or with secant steps on Phi(Tc) - Tc (PD_ITER_SECANT). On convergence fills out->A, Tc, Tf,
 * q_T3, dq_T3, iterations, contraction and returns PD_OK (Sec. 5 not checked yet); else PD_NO_COAST_SOLUTION
 * or PD_NO_CONVERGENCE with the reason. out->cond is that of phase 2. */
PulseStatus pd_sec4_iterate(const PdSec4 *s, const PulseIterOptions *opt, PulseDesign *out)
{
    const PulseIterOptions o = *opt;
    const double T3 = s->T3, d = s->d;
    const double a1 = s->w * (T3 - s->T1), a2 = s->w * (T3 - s->T2);
    double A[4] = {0.0, 0.0, 0.0, 0.0}, q3 = 0.0, dq3 = 0.0, Tc = 0.0, Tc_new = 0.0;
    double dprev = NAN, step = NAN, contraction = NAN, floor_tol;
    int it = 0, converged = 0, failed_at = 0;

    /* Sec. 4 iteration on the coast time, started from q(T3) = dq(T3) = 0, i.e. Tc = 0.
     * Converged when |Tc_new - Tc_old| <= rel_tol Tf, or when the corrections have stopped shrinking
     * at the round-off floor of the map (|dTc| <= floor_tol Tf; Eq. 26 solves lose about cond eps). */
    floor_tol = 1e3 * DBL_EPSILON * (out->cond > 1.0 ? out->cond : 1.0);
    if (o.method == PD_ITER_PAPER) {
        /* the paper's fixed point: Tc <- Phi(Tc) */
        for (it = 1; it <= o.max_iter; ++it) {
            if (!pd_sec4_step(s, Tc, A, &Tc_new, &q3, &dq3)) { failed_at = it; break; }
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
            if (!pd_sec4_step(s, Tc, A, &Tc_new, &q3, &dq3)) { failed_at = it; break; }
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
    return PD_OK;
}
