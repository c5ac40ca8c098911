/* The stick/slip decision rule (see fr_stickslip.h for the friction law and the tie-break). */
#include "fr_stickslip.h"

/* Mode at rest, Kim & Singh (2005) Eq. 3: stuck while |hold| <= fs, else slide in the direction of hold. */
FrictionMode fr_mode_at_rest(double hold, double dhold, double fs, double tol) {
    if (hold > fs + tol || (hold >= fs - tol && dhold > 0.0)) return FR_SLIDING_FORWARD;
    if (hold < -(fs + tol) || (hold <= -(fs - tol) && dhold < 0.0)) return FR_SLIDING_BACKWARD;
    return FR_STUCK;
}

/* Coulomb friction while sliding, Kim & Singh (2005) Eq. 3: f = fc sgn(v). */
double fr_coulomb(FrictionMode mode, double fc) {
    return (double)mode * fc;
}

const char *fr_status_text(int status) {
    switch (status) {
        case FR_OK:
            return "ok";
        case FR_ERR_INPUT:
            return "non-finite time, step size, input or input rate, or a step size <= 0";
        case FR_ERR_TOO_MANY_EVENTS:
            return "more stick/slip events in one step than the core allows (10000): use a shorter step";
        case FR_ERR_NONFINITE:
            return "the state became non-finite";
        case FR_ERR_STEP_TOO_LONG:
            return "the step spans more than 1e7 event-sampling intervals (1/8 of an oscillation period each; 1e4 "
                   "intervals, also 1/8 of the shortest time constant, with viscous friction b1 on mass 1): use a "
                   "shorter step";
        default:
            return "unknown failure";
    }
}

const char *fr_mode_name(int mode) {
    return mode > 0 ? "sliding forward" : mode < 0 ? "sliding backward" : "stuck";
}
