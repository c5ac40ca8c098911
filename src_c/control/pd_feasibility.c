/* Three-pulse design: Sec. 5, the closed-form mass-1 velocity (Eq. 28-41) and the bounds of Eq. 27 (Kim & Singh 2005); see pd_internal.h and pulse_design.h. */
#include "pd_internal.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------------------------------------ */
/* closed-form response and the velocity bound (Eq. 28-41)                                          */


void pd_make_steps(const double A[4], double fc, double T1, double T2, double T3, double Tf, PdSteps *s)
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
double pd_velocity1(const PdSteps *s, double M, double r, double w, double t)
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
void pd_velocity_minimum(const PdSteps *s, double M, double r, double w, double *vmin, double *tmin)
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


/* Sec. 5 bounds of a converged design (out->A, Tc, Tf filled): Eq. 27 (breakaway at t = 0, peak
 * input) and Eq. 28-41 (v1 > 0 on (0, Tf), exact minimum); sets out->status and out->message. */
PulseStatus pd_bounds(const PulsePlant *p, const PdSec4 *sc, PulseDesign *out)
{
    const PdInitial *x0 = sc->x0;
    const double *A = out->A;
    const double M = sc->M, r = p->osc.m2 / p->osc.m1;
    const double lev[3] = {A[0], A[0] - A[1], A[0] - A[1] + A[2]};
    const char *span[3] = {"[0,T1)", "[T1,T2)", "[T2,T3)"};
    /* spring force on mass 1 at the start: 0 from rest, k (x2 - x1)(0) from an initial state */
    const double f0 = x0 ? p->osc.k * x0->psi0 : 0.0;
    PdSteps stp;
    int i, imax = 0;
    pd_make_steps(A, p->osc.fc, sc->T1, sc->T2, sc->T3, out->Tf, &stp);
    if (x0) {
        stp.free = 1;
        stp.vf_c = p->osc.m2 * x0->v20 / M;
        stp.vf_s = p->osc.m2 * sc->w * x0->psi0 / M;
    }
    pd_velocity_minimum(&stp, M, r, sc->w, &out->v1_min, &out->t_v1_min);
    for (i = 1; i < 3; ++i)
        if (fabs(lev[i]) > fabs(lev[imax])) imax = i;
    out->status = PD_OK;
    out->message[0] = '\0';
    if (!x0 && !(A[0] > p->osc.fs)) {
        out->status = PD_A0_BELOW_STATIC;
        pd_msg_append(out->message, sizeof out->message, "Eq. 27: A0 = %.6g N <= fs = %.6g N; ", A[0], p->osc.fs);
    }
    if (x0 && !(A[0] + f0 > p->osc.fs)) { /* Eq. 3-4 at t = 0: u_s = A0 + k (x2 - x1) must exceed fs */
        out->status = PD_A0_BELOW_STATIC;
        pd_msg_append(out->message, sizeof out->message,
                      "Eq. 27 (breakaway at t = 0, Eq. 3-4): A0 + k (x2 - x1) = %.6g N + %.6g N <= fs = %.6g N; ",
                      A[0], f0, p->osc.fs);
    }
    if (!(fabs(lev[imax]) <= p->u_max)) {
        if (out->status == PD_OK) out->status = PD_AMPLITUDE_ABOVE_MAX;
        pd_msg_append(out->message, sizeof out->message, "Eq. 27: |u| = %.6g N on %s > u_max = %.6g N; ",
                   fabs(lev[imax]), span[imax], p->u_max);
    }
    if (!(out->v1_min > 0.0) || !(A[0] + f0 > p->osc.fc)) {
        if (out->status == PD_OK) out->status = PD_VELOCITY_NOT_POSITIVE;
        if (!x0)
            pd_msg_append(out->message, sizeof out->message,
                          "Eq. 28-41: mass-1 velocity v1 = %.4g m/s <= 0 at t = %.6g s (A0 = %.6g N, fc = %.6g N); ",
                          out->v1_min, out->t_v1_min, A[0], p->osc.fc);
        else
            pd_msg_append(out->message, sizeof out->message,
                          "Eq. 28-41: mass-1 velocity v1 = %.4g m/s <= 0 at t = %.6g s (A0 + k (x2 - x1)(0) = "
                          "%.6g N, fc = %.6g N); ", out->v1_min, out->t_v1_min, A[0] + f0, p->osc.fc);
    }
    pd_msg_end(out->message);
    if (out->status == PD_OK)
        pd_msg_append(out->message, sizeof out->message, "ok: %d iterations, Tf = %.9g s, v1_min = %.4g m/s",
                   out->iterations, out->Tf, out->v1_min);
    return out->status;
}

