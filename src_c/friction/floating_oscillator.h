/* FloatingOscillator: two masses joined by a spring k (and an optional damper c), friction on mass 1 and
 * the input force u on mass 1 (Kim & Singh 2005, Eq. 1-8):
 *
 *     m1 x1'' = u - f - b1 x1' + k (x2 - x1) + c (x2' - x1'),      m2 x2'' = -k (x2 - x1) - c (x2' - x1').
 *
 * (b1: optional viscous friction on mass 1; 0 in the paper.) With b1 = 0:
 * Slip phase, in the modal coordinates of Eq. 7-8 (x = V z, V = [[1, -m2/m1], [1, 1]], M = m1 + m2):
 *     theta'' = (u - fc sgn(x1'))/M,
 *     q'' + (c M/(m1 m2)) q' + omega^2 q = -(u - fc sgn(x1'))/M,   omega^2 = k M/(m1 m2)   (Eq. 7, 8);
 * with b1 > 0 the modes do not decouple, and the slip phase is the 4-state linear system of Eq. 1 solved
 * exactly as a whole: z(t) = exp(t A) z(0) with the input's constant and slope carried as extra states
 * (fr_expm.h), the exponential over one step cached per step size;
 * stuck phase (x1 held, x1' = 0; Eq. 55 with the damper): m2 eta'' + c eta' + k eta = 0, eta = x2 - x1,
 * holding force on mass 1: hold = u + k eta + c eta' (Eq. 4), stuck while |hold| <= fs (Eq. 3, 44).
 * Both phases are propagated in closed form from a segment origin; events are located on the closed form
 * (see fr_stickslip.h for the decision rule). The closed-form coefficients over one step are cached (keyed by
 * the step size and the parameters); a segment under a constant input is propagated step by step with them
 * and re-evaluated from its origin every FR_MODAL_REANCHOR steps and before any step that might hold an event
 * (see fosc_step). The state is plain data: copying it snapshots the plant. */
#ifndef FLOATING_OSCILLATOR_H
#define FLOATING_OSCILLATOR_H

#include <stddef.h>

#include "fosc_params.h"
#include "fr_modal.h"
#include "fr_stickslip.h"

/* FloatingOscillatorParams: fosc_params.h (shared with the controller designs). */

/* The slip phase with b1 > 0 as one linear system w' = A w, w = (x1 - x1(0), v1, x2 - x2(0), v2, F1, F1', G):
 * F1 = u - fc sgn(v1) + k (x2(0) - x1(0)) is the force on mass 1 beside the viscous, spring and damper terms
 * (affine in time), G = -k (x2(0) - x1(0)) the constant one on mass 2. */
#define FOSC_NW 7

/* With b1 > 0 a step may span at most this many event-sampling intervals (else FR_ERR_STEP_TOO_LONG): the
 * slip phase samples at 1/8 of its shortest time constant too, and each sample is a matrix exponential, so a
 * stiff b1 (say 1e15 N s/m) with a long step would otherwise take minutes. */
#define FOSC_MAX_SAMPLES_PER_STEP_VISCOUS 10000

/* Constants derived from the parameters (internal; derived again only when a parameter changes). */
typedef struct {
    FloatingOscillatorParams par;      /* the parameters they were derived from */
    double inv_M, inv_m1, inv_m2, rho; /* 1/(m1 + m2), 1/m1, 1/m2, m2/m1 */
    double alpha_q, kappa_q;           /* flexible mode of the slip phase: c/mu, k/mu, mu = m1 m2/M (Eq. 8) */
    double alpha_s, kappa_s;           /* mass 2 about the stuck mass 1: c/m2, k/m2 (Eq. 55) */
    double dt_q, dt_s;                 /* event sampling interval of each phase (1/8 period) [s] */
    double inv_omega_q, inv_omega_s;   /* 1/sqrt(kappa) of each phase [s] (+inf for k = 0) */
    FrModalPhi phi_q, phi_s;           /* each phase's closed-form coefficients over one step, t = h (NaN: none) */
    double dt_w;                       /* b1 > 0: event sampling interval of the slip phase [s] */
    double A_w[FOSC_NW * FOSC_NW];     /* b1 > 0: the slip phase's matrix (FOSC_NW) */
    double E_w[FOSC_NW * FOSC_NW];     /* b1 > 0: exp(E_t A_w), the slip phase over one step */
    double E_t;                        /* the time E_w is for (NaN: none) */
    double h_max;                      /* longest step [s] (FR_ERR_STEP_TOO_LONG beyond; see fosc_step) */
} FoscConstants;

/* Constants of the current segment (internal), from its origin, mode and input. */
typedef struct {
    double fric;                 /* friction while sliding: fc sgn(v1) [N] */
    double P0, P1;               /* net force on the rigid mode at the origin, u0 - fric [N], and its slope du [N/s] */
    double dtheta0, e0, de0, a0; /* theta', eta = x2 - x1, eta' and the active mode's acceleration at the origin */
    double y1_0;                 /* the active mode's rate at the origin: q' sliding, eta' stuck [m/s] */
} FoscSegment;

typedef struct {
    double t, x1, v1, x2, v2, a1, a2; /* [s], [m], [m/s], [m], [m/s], [m/s^2], [m/s^2] */
    double f;                         /* friction force on mass 1 [N]: fc sgn(v1) sliding, holding force stuck */
    double theta, dtheta, q, dq;      /* modal coordinates of Eq. 7-8: theta = (m1 x1 + m2 x2)/M,
                                         q = m1 (x2 - x1)/M [m], and their rates [m/s] */
    FrictionMode mode;
    long events;         /* number of mode changes so far */
    double t_last_event; /* [s], NaN if none yet */
    FrEventFn on_event;  /* called at every mode change; NULL after fosc_init, set it afterwards */
    void *event_ctx;
    double u; /* input force at the current time [N] */
    /* segment origin (internal): the closed form is evaluated from here */
    double seg_t, seg_x1, seg_v1, seg_x2, seg_v2; /* origin time and physical state */
    double seg_a1;                                /* acceleration of mass 1 at the origin used (slip) */
    double seg_hold;                              /* holding force at the origin [N] */
    double seg_u, seg_du;                         /* input at the origin [N] and its slope [N/s] */
    double seg_tol;                               /* round-off band of the stick/slip decision [N] */
    double ind_tau, ind_g[2], ind_dg[2];          /* event indicators and rates at segment time ind_tau */
    FoscSegment seg_c;                            /* the segment's constants */
    /* the current point's increments from the origin of the active mode (q sliding, eta = x2 - x1 stuck):
     * y - y0, y' - y'0, y' - y'0 - tau y''0, y'' - y''0, and y'' */
    double seg_dy, seg_dv, seg_rv, seg_da, seg_a;
    int n_prop;           /* steps propagated from the step's start since the last evaluation from the origin */
    int kinematics_only;  /* the last fosc_step was the common one (same segment, no event): mode, events and
                           * t_last_event are what they were before it */
    FoscConstants consts; /* step cache (internal) */
} FloatingOscillatorState;

/* Returns 0 if the parameters are valid; else nonzero, with a sentence in msg naming the parameter, its
 * value and the allowed range, e.g. "parameter k = -1 is out of range: must be >= 0 (N/m)". */
int fosc_check_params(const FloatingOscillatorParams *p, char *msg, size_t msg_len);

/* Initial state at time t0: mode from v1 and, at rest, from the holding force u0 + k (x2 - x1) + c v2
 * (stuck if its magnitude is <= fs; else a breakaway at t0, counted in events as if u0 were applied at t0 to
 * mass 1 stuck at rest). Clears the callback. */
void fosc_init(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t0, double x1, double v1,
               double x2, double v2, double u0);

/* Advances from t_start (authoritative; == s->t up to round-off) by h > 0 under u(t) = u0 + du (t - t_start),
 * exactly, through any number of stick/slip events. The parameters are those given to fosc_init; changed
 * ones take effect from t_start, as a new segment (p = &s->consts.par: the parameters the state has, not
 * compared). Returns FR_OK, or FR_ERR_INPUT (non-finite argument, h <= 0; state untouched),
 * FR_ERR_TOO_MANY_EVENTS, FR_ERR_NONFINITE. */
int fosc_step(FloatingOscillatorState *s, const FloatingOscillatorParams *p, double t_start, double h, double u0,
              double du);

#endif
