/* The stick/slip state machine shared by the friction plants.
 *
 * Friction law (Kim & Singh 2005, Eq. 3; Budai & Kovacs 2017, Eq. 1), static fs >= Coulomb fc >= 0:
 *   sliding (v != 0):  f = fc sgn(v)                 (Coulomb, opposing motion)
 *   at rest (v == 0):  f = hold       if |hold| <= fs (set-valued: whatever keeps the body at rest)
 *                      slide sgn(hold)  otherwise      (break away, or reverse)
 * where hold is the force needed to keep the body at rest (input plus spring and damper forces).
 *
 * Decision rule, in the manner of the Modelica Standard Library friction elements (one explicit machine
 * with three named modes; re-evaluated after every event until consistent):
 *   SLIDING_FORWARD   if hold >  fs + tol, or hold >= fs - tol and hold is growing (dhold > 0)
 *   SLIDING_BACKWARD  if hold < -fs - tol, or hold <= -fs + tol and hold is falling (dhold < 0)
 *   STUCK             otherwise (so |hold| <= fs + tol while stuck)
 * tol is a round-off band (FR_TOL_REL times the magnitude of the forces involved); inside it the trend of
 * the holding force decides, which makes the rule well defined when fs == fc.
 *
 * Events: slip -> rest where the sliding body's velocity falls through zero (the rule above then decides
 * stuck, reversal or continued sliding); stuck -> slip where |hold| rises above fs + tol. Frictionless
 * plants (fs == fc == 0) have no events: their mode is fixed at initialisation and carries no meaning. */
#ifndef FR_STICKSLIP_H
#define FR_STICKSLIP_H

#include <float.h>

typedef enum { FR_SLIDING_BACKWARD = -1, FR_STUCK = 0, FR_SLIDING_FORWARD = 1 } FrictionMode;

/* Called at every mode change (may be NULL): the time of the event and the modes before and after. */
typedef void (*FrEventFn)(void *ctx, double t, int old_mode, int new_mode);

/* Return codes of the plants' step functions. */
typedef enum {
    FR_OK = 0,
    FR_ERR_INPUT = 1,           /* non-finite time, step, input or input slope; or h <= 0 */
    FR_ERR_TOO_MANY_EVENTS = 2, /* more than FR_MAX_EVENTS_PER_STEP events in one step */
    FR_ERR_NONFINITE = 3,       /* the state became non-finite */
    FR_ERR_STEP_TOO_LONG = 4    /* the step spans more than FR_MAX_SAMPLES_PER_STEP event-sampling intervals */
} FrStatus;

#define FR_MAX_EVENTS_PER_STEP 10000
/* Bound on the work of one step's event search: the oscillator samples every 1/8 period, so a step of, say,
 * 1e300 s would never end; such a step is refused (FR_ERR_STEP_TOO_LONG) instead. */
#define FR_MAX_SAMPLES_PER_STEP 1e7
#define FR_TOL_REL (8.0 * DBL_EPSILON)

/* Mode of a body at rest (Kim & Singh 2005, Eq. 3 with the Modelica-style tie-break above):
 * hold = force needed to keep it at rest [N], dhold = rate of that force while held [N/s]. */
FrictionMode fr_mode_at_rest(double hold, double dhold, double fs, double tol);

/* Name of a mode in the papers' words: "sliding forward", "stuck", "sliding backward". */
const char *fr_mode_name(int mode);

/* A sentence saying what a FrStatus means (for log messages). */
const char *fr_status_text(int status);

/* Friction force while sliding in mode `mode` (Kim & Singh 2005, Eq. 3, first case): fc sgn(v). */
double fr_coulomb(FrictionMode mode, double fc);

#endif
