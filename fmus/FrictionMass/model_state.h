/* FrictionMass: internal state = the core's parameters (fixed after initialization) and state. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
#include "friction_mass.h"
typedef struct {
    FrictionMassParams p;
    FrictionMassState st;
} ModelState;
#endif
