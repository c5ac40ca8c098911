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
#include "pd_internal.h"
#include "fr_modal.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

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
    return sqrt(p->osc.k * (p->osc.m1 + p->osc.m2) / (p->osc.m1 * p->osc.m2));
}

/* ------------------------------------------------------------------------------------------------ */
/* input validation: physical ranges of the plant, the move and the switching times                 */

static int pd_positive_finite(double x) { return isfinite(x) && x > 0.0; }

static PulseStatus pd_validate(const PulsePlant *p, double d, double T1, double T2, double T3,
                            double cond_max, const PulseIterOptions *o, PulseDesign *out)
{
    const char *bad = "bad input: ";
    if (!pd_positive_finite(p->osc.m1))
        return pd_fail(out, PD_BAD_INPUT, "%sm1 = %g kg, allowed 0 < m1 < inf", bad, p->osc.m1);
    if (!pd_positive_finite(p->osc.m2))
        return pd_fail(out, PD_BAD_INPUT, "%sm2 = %g kg, allowed 0 < m2 < inf", bad, p->osc.m2);
    if (!pd_positive_finite(p->osc.k))
        return pd_fail(out, PD_BAD_INPUT, "%sk = %g N/m, allowed 0 < k < inf", bad, p->osc.k);
    if (!pd_positive_finite(p->osc.fc))
        return pd_fail(out, PD_BAD_INPUT, "%sfc = %g N, allowed 0 < fc < inf", bad, p->osc.fc);
    if (!(isfinite(p->osc.fs) && p->osc.fs >= p->osc.fc))
        return pd_fail(out, PD_BAD_INPUT, "%sfs = %g N, allowed fc = %g N <= fs < inf", bad, p->osc.fs, p->osc.fc);
    if (!(p->osc.c == 0.0))
        return pd_fail(out, PD_BAD_INPUT, "%sc = %g N s/m, allowed c = 0 (the design of Sec. 3-5 assumes no damper "
                       "between the masses)", bad, p->osc.c);
    if (!(p->osc.b1 == 0.0))
        return pd_fail(out, PD_BAD_INPUT, "%sb1 = %g N s/m, allowed b1 = 0 (the design of Sec. 3-5 assumes no viscous "
                       "friction on mass 1)", bad, p->osc.b1);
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

void pulse_response(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                    double t, double x[4])
{
    const double M = p->osc.m1 + p->osc.m2, r = p->osc.m2 / p->osc.m1, w = pulse_omega(p);
    double th = 0.0, dth = 0.0, q = 0.0, dq = 0.0;
    PdSteps s;
    int j;
    pd_make_steps(dsg->A, p->osc.fc, T1, T2, T3, dsg->Tf, &s);
    for (j = 0; j < 5; ++j) { /* Eq. 7, superposition of step responses, each by the modal closed form */
        FrModalIncrement flex;
        double dt = t - s.tau[j];
        if (!(dt > 0.0)) break;
        fr_modal_increment(0.0, w * w, 0.0, -s.a[j] / M, 0.0, dt, &flex); /* q'' + w^2 q = -a_j/M */
        th += s.a[j] * dt * dt / (2.0 * M);
        dth += s.a[j] * dt / M;
        q += flex.dy;
        dq += flex.dv;
    }
    x[0] = th - r * q; /* x = V z, Eq. 8 */
    x[1] = dth - r * dq;
    x[2] = th + q;
    x[3] = dth + dq;
}

void pulse_response_from(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                         const double x0[4], double t, double x[4])
{
    const double M = p->osc.m1 + p->osc.m2, w = pulse_omega(p);
    const double psi0 = x0[2] - x0[0], v20 = x0[3];
    double th, dth, q, dq, c, sn;
    pulse_response(p, dsg, T1, T2, T3, t, x); /* forced part, from rest */
    if (!(t > 0.0)) t = 0.0;
    /* free part of the initial state, in modal coordinates relative to x1(0) (Eq. 7-8) */
    c = cos(w * t);
    sn = sin(w * t);
    th = (p->osc.m2 * psi0 + p->osc.m2 * v20 * t) / M;
    dth = p->osc.m2 * v20 / M;
    q = p->osc.m1 * (psi0 * c + v20 * sn / w) / M;
    dq = p->osc.m1 * (-psi0 * w * sn + v20 * c) / M;
    x[0] += x0[0] + th - p->osc.m2 / p->osc.m1 * q;
    x[1] += dth - p->osc.m2 / p->osc.m1 * dq;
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
        const double M = p->osc.m1 + p->osc.m2;
        ini.th0 = p->osc.m2 * ini.psi0 / M;
        ini.dth0 = p->osc.m2 * ini.v20 / M;
        ini.q0 = p->osc.m1 * ini.psi0 / M;
        ini.dq0 = p->osc.m1 * ini.v20 / M;
    }
    return pd_design(p, d, T1, T2, T3, cond_max, &ini, opt, out);
}

/* Phase 1 of a design: the constants of Sec. 4 for this plant, move and switch times, the Eq. 26 matrix, its
 * conditioning (Eq. 43, completed) and A1..A3 per unit A0. Returns PD_OK or PD_ILL_CONDITIONED. */
static PulseStatus pd_setup(const PulsePlant *p, double d, double T1, double T2, double T3, double cond_max,
                            const PdInitial *x0, PdSec4 *s, PulseDesign *out)
{
    double a1, a2, b0[3];
    s->w = pulse_omega(p);
    s->M = p->osc.m1 + p->osc.m2;
    s->fc = p->osc.fc;
    s->d = d;
    s->T1 = T1;
    s->T2 = T2;
    s->T3 = T3;
    s->x0 = x0;
    s->qf3 = s->dqf3 = 0.0;
    if (x0) {
        const double c3 = cos(s->w * T3), s3 = sin(s->w * T3);
        s->qf3 = x0->q0 * c3 + x0->dq0 * s3 / s->w;
        s->dqf3 = -x0->q0 * s->w * s3 + x0->dq0 * c3;
    }
    a1 = s->w * (T3 - T1);
    a2 = s->w * (T3 - T2);
    s->E[0] = -1.0;     s->E[1] = 1.0;     s->E[2] = -1.0;
    s->E[3] = -cos(a1); s->E[4] = cos(a2); s->E[5] = -1.0;
    s->E[6] = -sin(a1); s->E[7] = sin(a2); s->E[8] = 0.0;

    /* Eq. 43 (completed): the determinant in closed form, exact to rounding near the singularity */
    out->det = -4.0 * sin(0.5 * a1) * sin(0.5 * a2) * sin(0.5 * (a1 - a2));
    out->cond = pd_cond2_3x3(s->E, out->det);
    if (!(out->cond <= cond_max) || !isfinite(out->cond))
        return pd_fail(out, PD_ILL_CONDITIONED,
                    "Eq. 26 matrix ill-conditioned (Eq. 43): cond = %.4g > cond_max = %.4g; singular when "
                    "omega(T3-T1), omega(T3-T2) or omega(T2-T1) = 2n pi; here /2pi = %.5f, %.5f, %.5f",
                    out->cond, cond_max, a1 / PD_TWO_PI, a2 / PD_TWO_PI, (a1 - a2) / PD_TWO_PI);

    b0[0] = -1.0;
    b0[1] = -cos(s->w * T3);
    b0[2] = -sin(s->w * T3);
    if (!pd_solve3(s->E, b0, s->a))
        return pd_fail(out, PD_ILL_CONDITIONED, "Eq. 26 matrix singular (Eq. 43): zero pivot, cond = %.4g",
                    out->cond);
    return PD_OK;
}

/* The design of pulse_design_three_opts (x0 = NULL: the paper's rest start) and of
 * pulse_design_three_from (x0: mass 1 at rest, mass 2 displaced and moving), in its phases: validation,
 * set-up (Eq. 26, 43), the coast time (the Sec. 4 iteration, or the scan, which checks Sec. 5 itself),
 * the bounds of Sec. 5. */
static PulseStatus pd_design(const PulsePlant *p, double d, double T1, double T2, double T3, double cond_max,
                             const PdInitial *x0, const PulseIterOptions *opt, PulseDesign *out)
{
    PulseIterOptions o = opt ? *opt : pulse_default_options();
    PdSec4 s;
    PulseStatus st;

    if (!out) return PD_BAD_INPUT;
    pd_clear_design(out);
    if (!p) return pd_fail(out, PD_BAD_INPUT, "bad input: plant is NULL");
    st = pd_validate(p, d, T1, T2, T3, cond_max, &o, out);
    if (st != PD_OK) return st;
    st = pd_setup(p, d, T1, T2, T3, cond_max, x0, &s, out);
    if (st != PD_OK) return st;
    if (o.method == PD_ITER_SCAN) return pd_scan(p, &s, &o, out);
    st = pd_sec4_iterate(&s, &o, out);
    if (st != PD_OK) return st;
    return pd_bounds(p, &s, out);
}
