/* FloatingOscillator: internal state = the core's parameters (fixed after initialization) and state. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
#include "floating_oscillator.h"
typedef struct {
    FloatingOscillatorParams p;
    FloatingOscillatorState st;
} ModelState;
#endif
