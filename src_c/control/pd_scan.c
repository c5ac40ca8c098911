/* Three-pulse design: the global scan over the coast time (PD_ITER_SCAN) (Kim & Singh 2005); see pd_internal.h and pulse_design.h. */
#include "pd_internal.h"

#include <math.h>
#include <string.h>

/* PD_ITER_SCAN: every root of R(Tc) (pd_sec4_residual) with 0 < Tc <= Tc_max, least Tc first, the first
 * that satisfies Sec. 5 taken (the paper's objective, Sec. 4: least coast time). Tc_max covers every
 * design within u_max, M dtheta(T3) <= M theta'(0) + (u_max - fc) T3, and twice the pure-coast time.
 * Grid: 48 geometric points up to h, then steps h = min(pi/(8 omega), Tc_max/64) (16 per flexible
 * period, capped at PD_SCAN_MAX_POINTS); each sign change is refined by bisection to adjacent doubles.
 * Roots closer together than the grid step may be missed. out->iterations counts the residual evaluations. */
PulseStatus pd_scan(const PulsePlant *p, const PdSec4 *sc, const PulseIterOptions *o, PulseDesign *out)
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

