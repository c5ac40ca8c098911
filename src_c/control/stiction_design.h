/* Stiction-aware four-switch-time pulse profile of Kim & Singh (2005), Sec. 7 (Eq. 44-69, Figs. 10-12).
 *
 * Plant: the floating oscillator with static/Coulomb friction on mass 1 (Eq. 1-8),
 *   m1 x1'' = u - f + k (x2 - x1),   m2 x2'' = k (x1 - x2),
 *   omega = sqrt(k (m1+m2)/(m1 m2)) (both masses moving), omega_s = sqrt(k/m2) (mass 1 stuck).
 *
 * Profile (Fig. 10), Sec. 7 sign convention u = A0 - A1 H(t-T1) - A2 H(t-T2) + ... (Eq. 59-64):
 *   u = A0            on [0, T1)
 *   u = A0 - A1       on [T1, T2)
 *   u = A0 - A1 - A2  on [T2, tau)  -- zero by Eq. 59; mass 1 slides to rest at tau in (T2, T3)
 *   u = 0             on [tau, T3)  -- mass 1 stuck at x1s; replaced by the spring-force compensation
 *   u = A3            on [T3, T4)
 *   u = 0             for t >= T4   -- mass 1 coasts to rest at Tf = T4 + Tc with no residual vibration
 *
 * Design: the algorithm of Fig. 11 (outer iteration on x1s by Eq. 67; inner iteration of Eq. 48-54 for
 * eta0, eta0', A3, Tc; Newton iteration Eq. 65 on tau solving Eq. 57-64 for A0, A1, A2), then the stick
 * test of Eq. 44 and, if requested, the spring-force compensation of Eq. 68 (sampled and held) or Eq. 69.
 * Pure C11, no allocation, no I/O, no globals. */
#ifndef STICTION_DESIGN_H
#define STICTION_DESIGN_H

#include "pulse_design.h"

/* The plant: PulsePlant of pulse_design.h (the friction core's FloatingOscillatorParams and u_max). */

typedef enum {
    SC_NONE = 0,          /* u = 0 on [tau, T3) */
    SC_SAMPLED_EQ68 = 1,  /* u = -k psi(t_n), t_n = tau + n Ts, held (Ts = 0: continuous Eq. 68) */
    SC_CONSTANT_EQ69 = 2, /* u = u_const on [tau, T3) */
    SC_AUTO = 3           /* none if Eq. 44 holds, else the admissible compensation with the smaller
                             peak holding force (Eq. 68 sampled at Ts, or Eq. 69) */
} StictionCompensation;

typedef enum {
    SD_OK = 0,
    SD_BAD_INPUT = 1,               /* non-finite or out-of-range parameter, or not 0<T1<T2<T3<T4 */
    SD_NO_CONVERGENCE = 2,          /* an iteration of Fig. 11 did not converge */
    SD_TAU_OUT_OF_RANGE = 3,        /* the stop time tau is not inside (T2, T3) */
    SD_AMPLITUDE_LIMIT = 4,         /* an input level exceeds u_max */
    SD_SINGULAR = 5,                /* Eq. 49 or Eq. 62 singular for these switch times */
    SD_INFEASIBLE = 6,              /* no real A3 (Eq. 49), no breakaway (A0 or A3 + k eta0 <= fs), or
                                       v1 reaches zero inside a sliding interval */
    SD_EQ44_VIOLATED = 7,           /* SC_NONE but |k (x2-x1)| > fs on [tau, T3]: design fields complete,
                                       but mass 1 will not stay stuck */
    SD_COMPENSATION_INFEASIBLE = 8  /* the requested compensation cannot keep |u + k(x2-x1)| <= fs */
} StictionStatus;

typedef struct {
    PulsePlant plant;
    double d;             /* commanded displacement [m] */
    double T[4];          /* switch times T1..T4 [s] */
    double A[4];          /* A0, A1, A2, A3 [N] (Sec. 7 convention above; A2 = A0 - A1 exactly) */
    double tau;           /* time mass 1 comes to rest [s] */
    double x1s;           /* stuck position of mass 1 [m] (Eq. 66) */
    double Tc;            /* coasting time after T4 [s] (Eq. 54) */
    double Tf;            /* final time T4 + Tc [s] */
    double psi0, dpsi0;   /* x2 - x1 [m] and x2' [m/s] at tau (Eq. 56-57) */
    double eta0, deta0;   /* x2 - x1 [m] and x2' [m/s] at T3 (Eq. 45, 48) */
    int needs_compensation;    /* 1 if Eq. 44 is violated */
    double spring_force_max;   /* max |k (x2 - x1)| over [tau, T3] [N] (exact), left side of Eq. 44 */
    double spring_force_range[2]; /* min and max of the signed k (x2 - x1) over [tau, T3] [N] */
    StictionCompensation compensation; /* the one applied (never SC_AUTO) */
    double u_const;            /* Eq. 69 level [N]: -(max + min of k(x2-x1))/2 */
    double Ts;                 /* sampling period of Eq. 68 [s]; 0 = continuous */
    double holding_force_max;  /* max |u + k (x2 - x1)| over [tau, T3] with the applied compensation [N] */
    int outer_iterations;      /* Eq. 67 updates */
    int tau_iterations;        /* Newton steps Eq. 65, summed over the outer iterations */
    double psi_start, v2_start; /* x2 - x1 [m] and v2 [m/s] at t = 0 (0, 0 from rest) */
    int status;                /* StictionStatus */
    char message[256];         /* names the failed condition and the values; empty on SD_OK */
} StictionDesign;

/* Design the profile. K_gain is the gain K of Eq. 67, 0 < K_gain < 2; K_gain = 0 selects a secant
 * estimate of the optimal gain 1/(1 - dx1(tau)/dx1s) at every step. Ts >= 0 is the sampling period of
 * the Eq. 68 compensation (used for SC_SAMPLED_EQ68 and SC_AUTO; 0 = continuous). Returns out->status;
 * on failure out->message names the condition and the values, and the fields computed so far are set
 * (the others are NaN). */
int stiction_design(const PulsePlant *p, double d, double T1, double T2, double T3, double T4,
                    double K_gain, StictionCompensation comp, double Ts, StictionDesign *out);

/* As stiction_design for a move that starts from a measured state, as in successive application (Sec. 6):
 * mass 1 at rest (stuck) at x0[0], mass 2 at x0[2] with velocity x0[3]; x0 = {x1 [m], v1 [m/s] (must be 0),
 * x2 [m], v2 [m/s]}, only x2 - x1 and v2 matter; x0 = NULL is the rest start of stiction_design (bit for bit).
 * Mass 1 slides forward on (0, tau), so the free response of the initial state superposes on the forced one
 * there (Eq. 57-66 with the free q, q' at tau on the right of Eq. 62 and theta(0) + theta'(0) t in Eq. 63-66);
 * the stuck phase, the stick test of Eq. 44 on [tau, T3] and the coast are those of the actual state. Breakaway
 * at t = 0 is A0 + k (x2 - x1)(0) > fs (Eq. 3-4). */
int stiction_design_from(const PulsePlant *p, double d, double T1, double T2, double T3, double T4,
                         double K_gain, StictionCompensation comp, double Ts, const double x0[4],
                         StictionDesign *out);

/* Input u(t) [N] of the designed profile, including the compensation on [tau, T3) (Eq. 68 held at
 * tau + n Ts, or Eq. 69). 0 for t < 0 and t >= T4. NaN if the design did not get as far as tau. */
double stiction_profile_u(const StictionDesign *s, double t);

/* The profile's first switch time later than t + eps [s] (T1, T2, the stop time tau where a compensation
 * starts, each Eq. 68 sample tau + n Ts before T3, T3, T4), or HUGE_VAL after T4 (or without a design up to
 * tau). Times relative to the start of the move, as for stiction_profile_u. */
double stiction_profile_next_switch(const StictionDesign *s, double t, double eps);

/* x2 - x1 [m] at t in [tau, T3] while mass 1 is stuck: psi0 cos ws(t-tau) + dpsi0 sin ws(t-tau)/ws. */
double stiction_stuck_psi(const StictionDesign *s, double t);

#endif
