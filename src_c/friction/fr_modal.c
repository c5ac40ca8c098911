/* Closed-form propagation of one mode y'' + alpha y' + kappa y = f0 + f1 t (see fr_modal.h). */
#include "fr_modal.h"
#include "fr_modal_inline.h"

#include <math.h>

/* 1/j!, j = 0..25 */
static const double INV_FACT[26] = {
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
    1.0 / 87178291200.0,
    1.0 / 1307674368000.0,
    1.0 / 20922789888000.0,
    1.0 / 355687428096000.0,
    1.0 / 6402373705728000.0,
    1.0 / 121645100408832000.0,
    1.0 / 2432902008176640000.0,
    1.0 / 51090942171709440000.0,
    1.0 / 1124000727777607680000.0,
    1.0 / 25852016738884976640000.0,
    1.0 / 620448401733239439360000.0,
    1.0 / 15511210043330985984000000.0,
};

/* RHO2_MAX[N - 2]: largest squared eigenvalue modulus rho^2 of tA for which N terms of the series give
 * the coefficients to 1e-17 relative: the first term left out of c1 (~1/6) is below N rho^(N-1)/(N+2)!,
 * the growth of Z^j near a double root included. */
static const double RHO2_MAX[] = {
    4e-34,
    6.67e-17,
    4.48e-11,
    4.1e-08,
    2.63e-06,
    4.42e-05,
    0.000344,
    0.00165,
    0.0057,
    0.0157,
    0.0364,
    0.0743,
    0.137,
    0.235,
    0.377,
    0.575,
    0.839,
    1.18,
    1.61,
    2.14,
    2.79,
};
#define SERIES_TERMS_MAX 22

/* Scalar phi1(z) = (e^z - 1)/z, phi2(z) = (e^z - 1 - z)/z^2, phi3(z) = (e^z - 1 - z - z^2/2)/z^3, real z <= 0:
 * a Horner series for |z| < 1 (then phi2 = 1/2 + z phi3, phi1 = 1 + z phi2, stable), else expm1 and the
 * recurrence phi_{j+1} = (phi_j - 1/j!)/z, which loses at most a few ulps for |z| >= 1. */
static void phi_scalar(double z, double *p1, double *p2, double *p3) {
    const double az = fabs(z);
    if (az < 1.0) {
        const int top = az == 0.0 ? 3 : (az <= 0.05 ? 11 : 21); /* truncation < 1e-19 */
        double s = INV_FACT[top];
        for (int j = top - 1; j >= 3; --j) s = INV_FACT[j] + z * s;
        *p3 = s;
        *p2 = 0.5 + z * s;
        *p1 = 1.0 + z * *p2;
    } else {
        *p1 = expm1(z) / z;
        *p2 = (*p1 - 1.0) / z;
        *p3 = (*p2 - 0.5) / z;
    }
}

/* Power series of the matrix phi functions, Cayley-Hamilton reduced: Z^j = p_j I + q_j Z with
 * Z^2 = T Z - D I (T = trace = -a, D = det = k). */
static void phi_series(double tau, double a, double k, double kappa, FrModalPhi *f) {
    const double T = -a, D = k;
    const double rho2 = a * a > k ? a * a : k; /* >= |eigenvalues|^2 of Z; <= 1 on this branch */
    int n = 2;
    while (n < SERIES_TERMS_MAX && rho2 > RHO2_MAX[n - 2]) ++n;
    double p = 1.0, q = 0.0, c0 = 0.0, c1 = 0.0;
    for (int j = 0; j < n; ++j) {
        c0 += p * INV_FACT[j + 2];
        c1 += q * INV_FACT[j + 2];
        const double pn = -D * q, qn = p + T * q;
        p = pn;
        q = qn;
    }
    /* phi2 = c0 I + c1 Z; phi1 = I + Z phi2 = (1 - D c1) I + (c0 + T c1) Z */
    const double d0 = 1.0 - D * c1, d1 = c0 + T * c1;
    f->p2_12 = c1 * tau;
    f->p2_22 = c0 - c1 * a;
    f->p1_11 = d0;
    f->p1_12 = d1 * tau;
    f->p1_21 = -d1 * kappa * tau;
    f->p1_22m1 = -D * c1 - d1 * a;
    f->p1_22 = 1.0 + f->p1_22m1;
}

/* Distinct real eigenvalues mu_s (slow) > mu_f (fast), well separated: phi(Z) = sum phi(mu_i) P_i. */
static void phi_spectral(double tau, double a, double k, double kappa, double sd, FrModalPhi *f) {
    const double mu_f = -0.5 * a - sd;
    const double mu_s = -k / (0.5 * a + sd); /* = -a/2 + sd without cancellation */
    const double dmu = mu_s - mu_f;
    double s1, s2, s3, g1, g2, g3;
    phi_scalar(mu_s, &s1, &s2, &s3);
    phi_scalar(mu_f, &g1, &g2, &g3);
    const double c1 = (s1 - g1) / dmu;
    f->p1_11 = (mu_s * g1 - mu_f * s1) / dmu;
    f->p1_12 = c1 * tau;
    f->p1_21 = -c1 * kappa * tau;
    f->p1_22 = (mu_s * s1 - mu_f * g1) / dmu;
    f->p1_22m1 = f->p1_22 - 1.0;
    f->p2_12 = (s2 - g2) / dmu * tau;
    f->p2_22 = (mu_s * s2 - mu_f * g2) / dmu;
}

/* Complex or close real eigenvalues (k > 3/16 here): e^Z = e^m (C I + S N), N = Z - m I, N^2 = disc I,
 * then phi1 = Z^-1 (e^Z - I), phi2 = Z^-1 (phi1 - I) with Z^-1 = [[-a, -tau], [kappa tau, 0]]/k. */
static void phi_oscillatory(double tau, double a, double k, double disc, FrModalPhi *f) {
    /* eC = e^m C, eS = e^m S with m = -a/2 (combined exponentials, so no overflow for large a) */
    double eC, eS;
    const double em = exp(-0.5 * a);
    if (disc > 0.0) {
        const double r = sqrt(disc);
        if (r > 1.0) {
            const double ep = exp(r - 0.5 * a), en = exp(-r - 0.5 * a);
            eC = 0.5 * (ep + en);
            eS = 0.5 * (ep - en) / r;
        } else {
            eC = em * cosh(r);
            eS = em * (sinh(r) / r);
        }
    } else if (disc < 0.0) {
        const double r = sqrt(-disc);
        eC = em * cos(r);
        eS = em * (sin(r) / r);
    } else {
        eC = em;
        eS = em;
    }
    const double E11 = eC + 0.5 * a * eS, E12 = eS * tau;
    const double E21_tau = -eS * k; /* E21 * tau */
    const double E22m1 = (eC - 0.5 * a * eS) - 1.0;
    const double G11 = E11 - 1.0;
    f->p1_11 = (-a * G11 - E21_tau) / k;
    f->p1_12 = (-a * E12 - tau * E22m1) / k;
    f->p1_21 = G11 / tau;
    f->p1_22 = eS;
    f->p1_22m1 = f->p1_22 - 1.0;
    f->p2_12 = (-a * f->p1_12 - tau * f->p1_22m1) / k;
    f->p2_22 = f->p1_12 / tau;
}

/* Short times (fr_modal_inline.h). */
int fr_modal_small(double alpha, double kappa, double t) { return fr_modal_small_inline(alpha, kappa, t); }

/* The coefficients of one mode over t: scalar for kappa == 0, else the regime's matrix phi functions. */
void fr_modal_phi(double alpha, double kappa, double t, FrModalPhi *f) {
    const double a = alpha * t, k = kappa * t * t;
    f->alpha = alpha;
    f->kappa = kappa;
    f->t = t;
    f->small = fr_modal_small(alpha, kappa, t);
    if (kappa == 0.0) { /* rigid mode or viscous mass: scalar phi functions of z = -alpha t */
        phi_scalar(-a, &f->s1, &f->s2, &f->s3);
        return;
    }
    if (f->small) {
        phi_series(t, a, k, kappa, f);
    } else {
        const double disc = 0.25 * a * a - k;
        const double sd = disc > 0.0 ? sqrt(disc) : 0.0;
        if (disc > 0.0 && sd >= 0.25 * a)
            phi_spectral(t, a, k, kappa, sd, f);
        else
            phi_oscillatory(t, a, k, disc, f);
    }
}

/* Exact solution of one mode over f->t (fr_modal_inline.h). */
void fr_modal_apply(const FrModalPhi *f, double v0, double a0, double f1, FrModalIncrement *r) {
    fr_modal_apply_inline(f, v0, a0, f1, r);
}

/* Exact solution of one mode (Kim & Singh 2005, Eq. 7; Budai & Kovacs 2017, Eq. 1 for kappa = 0). */
void fr_modal_increment(double alpha, double kappa, double v0, double a0, double f1, double t,
                        FrModalIncrement *r) {
    if (t == 0.0) { /* the origin itself: what the closed form gives there, without computing it */
        r->dy = r->dv = r->rv = 0.0;
        r->a = a0;
        r->small = 1;
        return;
    }
    FrModalPhi f = {0}; /* (every field: fr_modal_phi sets those of its regime only) */
    fr_modal_phi(alpha, kappa, t, &f);
    fr_modal_apply(&f, v0, a0, f1, r);
}

/* Sampling interval for bracketing: 1/8 of the undamped period of the mode. */
double fr_modal_sample_interval(double kappa) {
    return kappa > 0.0 ? 0.7853981633974483 / sqrt(kappa) : INFINITY;
}
