/* FrictionMass: a generalised mass with viscous damping and static/Coulomb friction under an input force,
 *
 *     m x'' + b x' + f = u,        Budai & Kovacs (2017), Eq. 1 (there u = -kp x(t_j), ZOH),
 *
 * f = fc sgn(x') while sliding, f = u (the holding force) while stuck with |u| <= fs (see fr_stickslip.h).
 * Between events the motion is propagated in closed form from a segment origin (time, state, mode, input)
 * that is kept while the mode and a constant input are unchanged; events (velocity zero, break-away) are
 * located on the closed form to a few ulps. The closed-form coefficients over one step are cached (keyed by
 * the step size and b/m); a sliding segment under a constant input is propagated step by step with them and
 * re-evaluated from its origin every FR_MODAL_REANCHOR steps and before any step that might hold an event
 * (see frmass_step). Units: x [m] (or rad), m [kg] (or kg m^2), forces [N] (or N m).
 *
 * The state is plain data: copying it snapshots the plant (including the callback pointers). */
#ifndef FRICTION_MASS_H
#define FRICTION_MASS_H

#include <stddef.h>

#include "fr_modal.h"
#include "fr_stickslip.h"

typedef struct {
    double m;  /* mass [kg], > 0 */
    double b;  /* viscous damping [N s/m], >= 0 */
    double fc; /* Coulomb friction [N], >= 0 */
    double fs; /* static friction [N], >= fc */
} FrictionMassParams;

typedef struct {
    double t, x, v, a; /* time [s], position [m], velocity [m/s], acceleration [m/s^2] at the current time */
    double f;          /* dry friction force [N] now: Coulomb fc*sgn(v) while sliding, holding force while stuck */
    FrictionMode mode;
    long events;         /* number of mode changes so far */
    double t_last_event; /* [s], NaN if none yet */
    FrEventFn on_event;  /* called at every mode change; NULL after frmass_init, set it afterwards */
    void *event_ctx;
    double u; /* input force at the current time [N] */
    /* segment origin (internal): the closed form is evaluated from here */
    double seg_t, seg_x, seg_v; /* origin time [s], position, velocity */
    double seg_a0;              /* acceleration at the origin used by the closed form [m/s^2] */
    double seg_u, seg_du;       /* input at the origin [N] and its slope [N/s] */
    double seg_tol;             /* round-off band of the stick/slip decision [N] */
    double ind_tau, ind_g, ind_dg; /* slip indicator sgn(v) v and its rate at segment time ind_tau (cache) */
    double seg_dx, seg_dv;         /* the current point's increments from the origin, x - seg_x, v - seg_v */
    /* step cache (internal): what does not change from step to step, kept to not recompute it */
    FrictionMassParams par; /* the parameters the segment and the cache were made with */
    double alpha, inv_m;    /* b/m [1/s], 1/m [1/kg] */
    FrModalPhi phi_h; /* closed-form coefficients of the sliding mode over one step, phi_h.t = h (NaN: none) */
    int n_prop;       /* steps propagated from the step's start since the last evaluation from the origin */
    int kinematics_only; /* the last frmass_step was the common one (same segment, no event): it changed t, x,
                          * v, a only; f, mode, events and t_last_event are what they were before it */
} FrictionMassState;

/* Returns 0 if the parameters are valid; else nonzero, with a sentence in msg naming the parameter, its
 * value and the allowed range, e.g. "parameter m = -1 is out of range: must be > 0 (kg)". */
int frmass_check_params(const FrictionMassParams *p, char *msg, size_t msg_len);

/* Initial state at time t0 (Budai & Kovacs 2017, Eq. 1): mode from v0, and at rest from the initial input
 * u0 (stuck if |u0| <= fs; else a breakaway at t0, counted in events as if u0 were applied at t0 to the mass
 * stuck at rest). Clears the callback. */
void frmass_init(FrictionMassState *s, const FrictionMassParams *p, double t0, double x0, double v0, double u0);

/* Advances from t_start (authoritative; == s->t up to round-off) by h > 0 under u(t) = u0 + du (t - t_start),
 * exactly, through any number of stick/slip events. The parameters are those given to frmass_init; changed
 * ones take effect from t_start, as a new segment (p = &s->par: the parameters the state has, not compared).
 * Returns FR_OK, or FR_ERR_INPUT (non-finite argument, h <= 0; state untouched), FR_ERR_TOO_MANY_EVENTS,
 * FR_ERR_NONFINITE. */
int frmass_step(FrictionMassState *s, const FrictionMassParams *p, double t_start, double h, double u0, double du);

#endif
