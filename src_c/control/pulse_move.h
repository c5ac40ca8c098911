/* One design procedure for every move of the PulseSequencer (Kim & Singh 2005, Sec. 3-7), the first one and
 * each move of successive application (Sec. 6), from rest or from a measured state.
 *
 * Search window. A move of size d > 0 starting with mass 1 at rest and mass 2 at x2 - x1 = psi with velocity
 * v2 is designed at the switch times scale * (T1, T2, T3[, T4]) for scale = 1, 1/2, ..., 2^-(n_scales - 1)
 * (the first move: n_scales = 1, the user's switch times; successive moves: MOVE_SUCCESSIVE_SCALES). At each
 * scale the three-pulse profile tries, in order, the paper's fixed-point iteration (Sec. 4), its secant
 * variant and the global scan over the coast time (PD_ITER_SCAN: 0 < Tc <= Tc_max with Tc_max covering every
 * design within u_max, a grid of 16 points per flexible period 2 pi/omega after 48 geometric points near 0,
 * capped at PD_SCAN_MAX_POINTS; see pd_scan.c); the stiction-aware profile runs the algorithm of Fig. 11.
 *
 * Rule. Of the feasible designs found in the window the one with the least final time Tf is kept (the
 * paper's objective, least coast time; for successive moves also the least time for a mis-estimated friction
 * to act). Designs whose Tf agree to MOVE_TF_TIE relative are the same design found twice: the first found
 * is kept (scale 1 before 1/2, the paper's iteration before the secant before the scan), so where the paper's
 * iteration succeeds its design is the one played, bit for bit. The alternatives are listed in
 * Move.alternatives (the PulseSequencer logs them at logEvents).
 *
 * Refusal. Only where no design in the window is feasible; Move.binding names the binding constraint
 * (u_max, v1 > 0, A0 > fs, the mass ratio, conditioning, ...) and Move.message its numbers: the verdict of the
 * paper's iteration at the user's switch times when it converged to a design that violates Sec. 5, else that
 * of the scan (the least-Tc root's violated condition, or no root in the window), else of the stiction design.
 * Before any search the necessary condition d >= hypot(psi, v2/omega_s) is tested (pulse_design.c: no move
 * with v1 >= 0 can remove more vibration of mass 2 than mass 1 travels).
 *
 * Pure computation: no I/O, no allocation, no global state. Units SI. */
#ifndef PULSE_MOVE_H
#define PULSE_MOVE_H

#include "pulse_design.h"
#include "stiction_design.h"

/* The profile a PulseSequencer plays (its parameter "profile"). */
typedef enum {
    PROFILE_THREE_PULSE = 0, /* Sec. 3-5, designed */
    PROFILE_STICTION = 1,    /* Sec. 7, designed, with spring-force compensation */
    PROFILE_MANUAL = 2       /* the user's amplitudes at the user's switch times, not designed */
} ProfileKind;

/* The binding constraint of a refused move. */
typedef enum {
    MOVE_FEASIBLE = 0,
    MOVE_BAD_INPUT = 1,      /* a parameter out of range (the message names it) */
    MOVE_U_MAX = 2,          /* an input level above u_max (Eq. 27) */
    MOVE_V1_POSITIVE = 3,    /* mass 1 would stop or reverse before Tf (Eq. 28-41) */
    MOVE_A0_ABOVE_FS = 4,    /* the input cannot break mass 1 away (Eq. 27, Eq. 3-4) */
    MOVE_MASS_RATIO = 5,     /* v1 > 0 fails and m1/m2 <= MOVE_MASS_RATIO_BOUND: v1 > 0 in the coast is
                                impossible (Eq. 32) */
    MOVE_CONDITIONING = 6,   /* the Eq. 26 matrix is (near) singular, cond > cond_max (Eq. 43); or Eq. 49/62 */
    MOVE_NO_COAST_TIME = 7,  /* no coast time in the window solves the design equations */
    MOVE_VIBRATION = 8,      /* d < hypot(x2 - x1, v2/omega_s): no move can remove the vibration of mass 2 */
    MOVE_STICK = 9,          /* mass 1 does not stay stuck on [tau, T3] (Eq. 44) with the compensation asked */
    MOVE_STOP_TIME = 10      /* the stop time tau of the stiction profile is not in (T2, T3) */
} MoveConstraint;

#define MOVE_SUCCESSIVE_SCALES 16 /* successive moves: switch times x 1, 1/2, ..., 2^-15 */
#define MOVE_MASS_RATIO_BOUND 0.21723362821122166 /* -min sin(x)/x (at tan x = x, x = 4.4934; Eq. 31-32) */
#define MOVE_TF_TIE 1e-9          /* designs with |Tf - Tf'| <= MOVE_TF_TIE Tf are one design */

/* What the user asked for: the profile and its parameters. */
typedef struct {
    ProfileKind profile;
    double T[4];                       /* switch times T1 < T2 < T3 (< T4, stiction) [s] */
    double A_manual[4];                /* PROFILE_MANUAL: A0..A3 [N] (u = A0, A0-A1, A0-A1+A2, A0-A1+A2-A3) */
    double cond_max;                   /* Eq. 43 bound, >= 1 */
    double K_gain;                     /* stiction: gain of Eq. 67 (0: secant) */
    StictionCompensation compensation; /* stiction: the compensation on [tau, T3) */
    double Ts;                         /* stiction: sampling period of Eq. 68 [s] */
} MoveSettings;

/* One designed move. */
typedef struct {
    ProfileKind profile;
    double T[4];        /* the switch times played [s] */
    double scale;       /* of the user's switch times */
    PulseDesign pd;     /* PROFILE_THREE_PULSE */
    StictionDesign sd;  /* PROFILE_STICTION */
    double A_manual[4]; /* PROFILE_MANUAL */
    int status;         /* 0 feasible; else the design status of the verdict (PulseStatus or StictionStatus) */
    int eq44_played;    /* SD_EQ44_VIOLATED with compensation = SC_NONE: complete, played with a warning */
    MoveConstraint binding;
    int candidates;     /* feasible designs found in the window */
    char message[400];  /* refusal: the verdict with its numbers; else the kept design */
    char alternatives[400]; /* the other feasible designs of the window (scale, method, Tf) */
} Move;

/* Design the move of size d > 0 [m] from x0 = {x1, v1 = 0, x2, v2} (NULL: at rest) over n_scales >= 1 switch-
 * time scales (see the top of this file). Returns m->status: 0, or the verdict (m->binding, m->message).
 * PROFILE_MANUAL is not designed (status 0, the user's amplitudes). */
int move_design(const PulsePlant *p, const MoveSettings *s, double d, const double x0[4], int n_scales, Move *m);

/* Input [N] of the move at time t after its start (positive direction; 0 before and after the pulses). */
double move_u(const Move *m, double t);

/* Final time Tf of the move (the manual profile: T3) [s]. */
double move_tf(const Move *m);

/* Start of the coast after the last pulse, relative to the move's start [s]: T3, or T4 (stiction). */
double move_coast_start(const Move *m);

/* What a PulseSequencer publishes about its move. */
typedef struct {
    double A[4];   /* amplitudes A0..A3 [N] (the convention of the profile) */
    double Tc, Tf; /* coast and final time [s] (manual: 0 and T3) */
    double tau;    /* stiction profile: the time mass 1 stops [s]; -1 otherwise */
    double cond;   /* three-pulse: condition number of Eq. 26; 0 otherwise */
    double v1_min; /* three-pulse: least mass-1 velocity of the design [m/s]; 0 otherwise */
} MoveSummary;

MoveSummary move_summary(const Move *m);

/* Short name of a binding constraint, e.g. "u_max", "v1 > 0". */
const char *move_constraint_name(MoveConstraint c);

/* The binding constraint of a refused three-pulse design (its status and the plant's mass ratio). */
MoveConstraint move_constraint_of_pulse(const PulsePlant *p, const PulseDesign *d, double T3);

/* The binding constraint of a refused stiction design. */
MoveConstraint move_constraint_of_stiction(const StictionDesign *d);

#endif
