/* Closed-form propagation of one mode of a piecewise-linear mechanical plant:
 *
 *     y'' + alpha y' + kappa y = f0 + f1 t,     alpha >= 0, kappa >= 0,
 *
 * (rigid mode: alpha = kappa = 0; viscous mass: kappa = 0; damped oscillator: kappa > 0, under-, critically
 * or over-damped). With X = (y, y') the exact solution over t is
 *
 *     X(t) - X(0) = t phi1(tA) X'(0) + t^2 phi2(tA) (0, f1),    A = [[0, 1], [-kappa, -alpha]],
 *
 * phi1(Z) = sum Z^j/(j+1)!, phi2(Z) = sum Z^j/(j+2)!, X'(0) = (y'(0), y''(0)), y''(0) = f0 - alpha y'(0) -
 * kappa y(0). The phi functions are evaluated without cancellation in every regime: for kappa = 0 the scalar
 * phi_j(-alpha t) (series, or expm1); for kappa > 0 a power series of the 2x2 matrix while |alpha t| <= 1 and
 * kappa t^2 <= 1, the spectral form with expm1 for well separated real eigenvalues (over-damped), and
 * exp/cos/sin (or cosh/sinh near critical damping) otherwise.
 * The solution is returned as increments from the origin, so it is exact at t = 0 and loses nothing to the
 * magnitude of y(0).
 *
 * The phi functions depend on (alpha, kappa, t) only, not on the state or the input: fr_modal_phi computes
 * them once (FrModalPhi) and fr_modal_apply propagates any (y'(0), y''(0), f1) over that t with a few
 * multiplications. The plants keep the coefficients of one communication step h, so that the matrix
 * exponential is computed once per step size (DESIGN.md, principle 1); fr_modal_increment is the two in one. */
#ifndef FR_MODAL_H
#define FR_MODAL_H

typedef struct {
    double dy; /* y(t) - y(0) */
    double dv; /* y'(t) - y'(0) */
    double rv; /* y'(t) - y'(0) - t y''(0): free of cancellation when small != 0 (and when kappa == 0) */
    double a;  /* y''(t) */
    int small; /* 1 for short times, |alpha t| <= 1 and kappa t^2 <= 1 (use rv there, dv beyond) */
} FrModalIncrement;

/* The coefficients of the closed form over the time t of one mode (alpha, kappa): for kappa > 0 the entries
 * of phi1(tA) and the second column of phi2(tA), for kappa == 0 the scalar phi1..3(-alpha t). */
typedef struct {
    double alpha, kappa, t;                     /* what they are for */
    int small;                                  /* as in FrModalIncrement */
    double p1_11, p1_12, p1_21, p1_22, p1_22m1; /* phi1(tA) (times t off the diagonal), p1_22 - 1 */
    double p2_12, p2_22;                        /* second column of phi2(tA) (p2_12 times t) */
    double s1, s2, s3;                          /* kappa == 0: phi1, phi2, phi3 of z = -alpha t */
} FrModalPhi;

/* 1 for short times, |alpha t| <= 1 and kappa t^2 <= 1: the small flag of FrModalIncrement. */
int fr_modal_small(double alpha, double kappa, double t);

/* The coefficients over t >= 0 (the costly part of fr_modal_increment: series, exp, cos/sin or expm1). */
void fr_modal_phi(double alpha, double kappa, double t, FrModalPhi *f);

/* The exact solution over f->t from y'(0) = v0, y''(0) = a0 under the input slope f1, with the coefficients
 * f: the same numbers, bit for bit, as fr_modal_increment(f->alpha, f->kappa, v0, a0, f1, f->t, r). */
void fr_modal_apply(const FrModalPhi *f, double v0, double a0, double f1, FrModalIncrement *r);

/* Propagation by cached coefficients, step after step (plants under a constant input): the round-off grows
 * by a few ulps per step, so a plant re-evaluates from its segment origin at least every FR_MODAL_REANCHOR
 * steps, and treats values within FR_MODAL_PROP_ULPS ulps (of the quantities summed) as undecided. */
#define FR_MODAL_REANCHOR 64
#define FR_MODAL_PROP_ULPS 512

/* Exact solution of y'' + alpha y' + kappa y = f0 + f1 t over t >= 0 from y'(0) = v0, y''(0) = a0
 * (Kim & Singh 2005, Eq. 7, one decoupled mode; Budai & Kovacs 2017, Eq. 1 with kappa = 0). */
void fr_modal_increment(double alpha, double kappa, double v0, double a0, double f1, double t,
                        FrModalIncrement *r);

/* Longest sampling interval for event bracketing on this mode: 1/8 of the undamped period 2 pi/sqrt(kappa)
 * (so no oscillation can hide a double crossing between samples), or +infinity when kappa == 0. */
double fr_modal_sample_interval(double kappa);

#endif
