/* Integrator: no internal state beyond the variable store. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
typedef struct {
    int unused;
} ModelState;
#endif
