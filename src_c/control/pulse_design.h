/* Three-pulse pulse-amplitude design for the floating oscillator with Coulomb friction
 * (Kim & Singh 2005, "Controller Design for Flexible Systems With Friction: Pulse Amplitude Control",
 * J. Dyn. Sys., Meas., Control 127, Sec. 3-5, Eq. 11-43).
 *
 * Plant (Eq. 1-2): m1 x1'' + k (x1 - x2) = u - f,  m2 x2'' + k (x2 - x1) = 0, friction f on mass 1.
 * While mass 1 slides forward the friction is the constant fc (Eq. 5), so the plant is linear with a
 * biased input (Eq. 11). The input is the three-pulse profile of Fig. 2(a):
 *
 *     u(t) = A0            0  <= t < T1
 *          = A0 - A1       T1 <= t < T2
 *          = A0 - A1 + A2  T2 <= t < T3
 *          = 0             T3 <= t        (A0 - A1 + A2 - A3 = 0, Eq. 13)
 *
 * after which the system coasts to rest at Tf against friction. The amplitudes place zeros of the
 * time-delay filter (Eq. 12) on the flexible poles +-j omega (Eq. 14-15) and bring the rigid mode to d
 * (Eq. 16); the design is computed with the paper's iteration of Sec. 4 (Eq. 25, 26, 16, 19) and then
 * checked against the bounds of Sec. 5 (Eq. 27-41) and the conditioning of Eq. 26 (Eq. 43).
 *
 * Pure computation: no I/O, no allocation, no global state. Units SI: kg, N/m, N, m, s.
 */
#ifndef PULSE_DESIGN_H
#define PULSE_DESIGN_H

#include "fosc_params.h"

/* The plant of a design: the floating oscillator with friction on mass 1 (Table 1 of the paper), described by
 * the friction core's own parameters (fosc_params.h; the designs assume no damper, osc.c = 0, and fc > 0), and
 * the peak input u_p of Eq. 27. Shared by the three-pulse and the stiction-aware designs. */
typedef struct {
    FloatingOscillatorParams osc; /* m1, m2 [kg], k [N/m], c [N s/m], fc, fs [N] */
    double u_max;                 /* peak input u_p of Eq. 27 [N] */
} PulsePlant;

typedef enum {
    PD_OK = 0,
    PD_BAD_INPUT,             /* non-physical plant, displacement or switching times, NaN, NULL */
    PD_ILL_CONDITIONED,       /* Eq. 26 matrix singular or cond > cond_max (Eq. 43) */
    PD_NO_COAST_SOLUTION,     /* Eq. 16 has no real root with positive coast velocity at some iterate:
                                 at the paper's start its constant term is -d < 0 so a root exists;
                                 later it fails when the iterates run away (diverging iteration) */
    PD_NO_CONVERGENCE,        /* Sec. 4 iteration did not converge within the iteration cap */
    PD_A0_BELOW_STATIC,       /* Eq. 27: A0 <= fs, the first pulse cannot break mass 1 away */
    PD_AMPLITUDE_ABOVE_MAX,   /* Eq. 27: an applied input level |u| exceeds u_max */
    PD_VELOCITY_NOT_POSITIVE  /* Eq. 28-41: mass-1 velocity reaches zero in (0, Tf) */
} PulseStatus;

/* Outer update of the Sec. 4 iteration on the coast time Tc. */
typedef enum {
    PD_ITER_PAPER = 0,  /* plain fixed-point iteration, exactly as in the paper */
    PD_ITER_SECANT = 1, /* secant steps on Phi(Tc) - Tc over the same map (converges where the
                           paper's map is repelling, |Phi'| >= 1, e.g. in the Fig. 7 band) */
    PD_ITER_SCAN = 2    /* no iteration: the direct form of the same equations (Eq. 19 fixes A0 for a
                           trial Tc, Eq. 16 leaves a scalar residual), every root bracketed on a grid
                           in Tc and bisected; the least-Tc root satisfying Sec. 5 is returned (global,
                           finds designs the iterations miss; max_iter and rel_tol unused) */
} PulseIteration;

typedef struct {
    int max_iter;           /* cap on evaluations of the Sec. 4 map, >= 1 */
    double rel_tol;         /* convergence when |Tc_new - Tc_old| <= rel_tol * Tf, > 0 */
    PulseIteration method;
} PulseIterOptions;

#define PULSE_DEFAULT_MAX_ITER 1000
#define PULSE_DEFAULT_REL_TOL 1e-14

typedef struct {
    double A[4];             /* A0..A3 [N] (Eq. 11) */
    double Tc, Tf;           /* coast time Tf - T3 and final time (Eq. 19) [s] */
    double cond;             /* 2-norm condition number of the Eq. 26 matrix [-] */
    double det;              /* its determinant, -4 sin(a1/2) sin(a2/2) sin((a1-a2)/2) with
                                a1 = omega (T3 - T1), a2 = omega (T3 - T2) [-] */
    double q_T3, dq_T3;      /* flexible state at T3 demanded by Eq. 25 [m], [m/s] */
    double v1_min, t_v1_min; /* least mass-1 velocity over the interior candidates of (0, Tf)
                                (stationary points of the closed form and T1, T2, T3) [m/s], [s] */
    double contraction;      /* last ratio of successive Tc corrections, estimates Phi'(Tc) [-] */
    int iterations;          /* evaluations of the Sec. 4 map */
    PulseStatus status;
    char message[256];       /* "ok" or the violated condition with its values */
} PulseDesign;

/* Default options: the paper's fixed-point iteration, 1000 iterations, 1e-14 relative. */
PulseIterOptions pulse_default_options(void);

/* Natural frequency of the flexible mode, omega = sqrt(k (m1 + m2) / (m1 m2)) (Eq. 8) [rad/s]. */
double pulse_omega(const PulsePlant *p);

/* Three-pulse design for the rest-to-rest move 0 -> d with switching times 0 < T1 < T2 < T3,
 * by the paper's iteration (Sec. 4). cond_max bounds the condition number of the Eq. 26 matrix
 * (>= 1; INFINITY disables the check but a singular matrix is always refused). The design is filled
 * whenever the iteration converged, also when a bound of Sec. 5 is violated (status says which). */
PulseStatus pulse_design_three(const PulsePlant *p, double d, double T1, double T2, double T3,
                               double cond_max, PulseDesign *out);

/* As pulse_design_three with explicit iteration options (NULL: defaults). */
PulseStatus pulse_design_three_opts(const PulsePlant *p, double d, double T1, double T2, double T3,
                                    double cond_max, const PulseIterOptions *opt, PulseDesign *out);

/* Three-pulse design for a move that does not start at rest, as in successive application (Sec. 6) after
 * a move with mis-estimated friction: mass 1 at rest (stuck) at x0[0], mass 2 at x0[2] with velocity
 * x0[3]; x0 = {x1 [m], v1 [m/s] (must be 0), x2 [m], v2 [m/s]}; only x2 - x1 and v2 matter. The move
 * brings both masses to rest at x1(0) + d with zero residual vibration, mass 1 sliding forward on (0, Tf).
 * By linearity (mass 1 slides with friction fc throughout) the free response of the initial state adds
 * to the forced one: the forced flexible state required at T3 is Eq. 25's minus the free q, q' at T3
 * (Eq. 26 right-hand side), and the rigid mode gains theta(0) + theta'(0) t, theta(0) = m2 (x2 - x1)/M,
 * theta'(0) = m2 v2/M (Eq. 16-19). Checked as pulse_design_three_opts, with Eq. 27's breakaway in its
 * general form A0 + k (x2 - x1)(0) > fs (Eq. 3-4) and the exact least v1 over (0, Tf) including the free
 * response. x0 = NULL, or an x0 with x2 = x1 and v2 = 0, gives the rest design (same amplitudes, bit for
 * bit). Necessary for a feasible design (any input, v1 >= 0): d >= hypot(x2 - x1, v2/omega_s),
 * omega_s = sqrt(k/m2) (see pulse_design.c). */
PulseStatus pulse_design_three_from(const PulsePlant *p, double d, double T1, double T2, double T3,
                                    double cond_max, const double x0[4], const PulseIterOptions *opt,
                                    PulseDesign *out);

/* Input u(t) of the designed profile [N] (Fig. 2(a)); 0 for t < 0 and t >= T3. */
double pulse_profile_u(const PulseDesign *dsg, double T1, double T2, double T3, double t);
/* The three-pulse profile's first switch time later than t + eps [s] (T1, T2, T3), HUGE_VAL after T3. */
double pulse_profile_next_switch(double T1, double T2, double T3, double t, double eps);

/* Closed-form response at time t of the floating oscillator started at rest at 0, under the designed
 * profile, assuming mass 1 slides forward (friction fc) until Tf and rests after (Eq. 7, 11):
 * x = {x1 [m], v1 [m/s], x2 [m], v2 [m/s]}. */
void pulse_response(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                    double t, double x[4]);

/* As pulse_response for a design of pulse_design_three_from started in x0 (same layout), t >= 0. */
void pulse_response_from(const PulsePlant *p, const PulseDesign *dsg, double T1, double T2, double T3,
                         const double x0[4], double t, double x[4]);

/* Short name of a status, e.g. "PD_OK". */
const char *pulse_status_name(PulseStatus s);

#endif /* PULSE_DESIGN_H */
