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
