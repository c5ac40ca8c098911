/* Parameters of the floating oscillator (Kim & Singh 2005, Eq. 1-8, Table 1): the one plant description shared
 * by the friction core (floating_oscillator.h) and the controller designs (src_c/control). */
#ifndef FOSC_PARAMS_H
#define FOSC_PARAMS_H

typedef struct {
    double m1, m2; /* masses [kg], > 0 */
    double k;      /* spring stiffness [N/m], >= 0 */
    double c;      /* damper between the masses [N s/m], >= 0 */
    double fc;     /* Coulomb friction on mass 1 [N], >= 0 */
    double fs;     /* static friction on mass 1 [N], >= fc */
    double b1;     /* viscous friction on mass 1 [N s/m], >= 0 (0 in the paper) */
} FloatingOscillatorParams;

#endif
