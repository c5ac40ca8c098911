/* Internals of the three-pulse design (pulse_design.h), shared by its parts, one concern per file:
 *   pd_messages.c     status names and message formatting
 *   pd_linalg.c       3x3 linear algebra of Eq. 26 (pivoted solve, 2-norm condition number)
 *   pd_sec4.c         the Sec. 4 equations (Eq. 25, 26, 16-19) and the paper's iteration (plain or secant)
 *   pd_feasibility.c  Sec. 5: the closed-form mass-1 velocity and the bounds Eq. 27-41
 *   pd_scan.c         the global scan over the coast time (PD_ITER_SCAN)
 *   pulse_design.c    the public functions: validation, set-up, the phases in order, the response
 * Not part of the interface: no caller outside src_c/control includes this file. */
#ifndef PD_INTERNAL_H
#define PD_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "pulse_design.h"

#define PD_TWO_PI 6.28318530717958647692
#define PD_SCAN_MAX_POINTS 20000.0 /* cap on the PD_ITER_SCAN grid in Tc */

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


typedef struct {
    double a[5], tau[5]; /* steps of the friction-biased input, Eq. 11 */
    int free;            /* the move starts from an initial state: add its free response */
    double vf_c, vf_s;   /* free mass-1 velocity vf_c (1 - cos w t) + vf_s sin w t [m/s] with
                            vf_c = m2 v2(0)/M, vf_s = m2 omega psi0/M (mass 1 at rest at 0) */
} PdSteps;

/* messages (pd_messages.c) */
void pd_msg_append(char *buf, size_t cap, const char *fmt, ...);
/* Drops the "; " that separates appended reasons from the last one. */
void pd_msg_end(char *buf);
PulseStatus pd_fail(PulseDesign *out, PulseStatus st, const char *fmt, ...);

/* 1 - cos x without cancellation for small x. */
static inline double pd_one_minus_cos(double x)
{
    double s = sin(0.5 * x);
    return 2.0 * s * s;
}

/* Eq. 26 linear algebra (pd_linalg.c) */
double pd_cond2_3x3(const double E[9], double det);
int pd_solve3(const double A_in[9], const double b_in[3], double x[3]);

/* Sec. 4 (pd_sec4.c) */
int pd_sec4_linear(const PdSec4 *s, double Tc_old, double b[3], double *al, double *be, double *ga, double *de,
                   double *q3, double *dq3);
int pd_sec4_step(const PdSec4 *s, double Tc_old, double A[4], double *Tc_new, double *q3, double *dq3);
int pd_sec4_residual(const PdSec4 *s, double Tc, double A[4], double *R, double *q3, double *dq3);
PulseStatus pd_sec4_iterate(const PdSec4 *s, const PulseIterOptions *o, PulseDesign *out);

/* Sec. 5 (pd_feasibility.c) */
void pd_make_steps(const double A[4], double fc, double T1, double T2, double T3, double Tf, PdSteps *s);
double pd_velocity1(const PdSteps *s, double M, double r, double w, double t);
void pd_velocity_minimum(const PdSteps *s, double M, double r, double w, double *vmin, double *tmin);
PulseStatus pd_bounds(const PulsePlant *p, const PdSec4 *sc, PulseDesign *out);

/* the global scan (pd_scan.c) */
PulseStatus pd_scan(const PulsePlant *p, const PdSec4 *sc, const PulseIterOptions *o, PulseDesign *out);

#endif
