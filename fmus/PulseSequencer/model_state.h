/* PulseSequencer: the controller core's state (sequencer.h) and the settings read from the parameters. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
#include "sequencer.h"
typedef struct {
    PulsePlant plant;      /* the design model as given (the core adapts its own copy) */
    SequencerSettings set; /* profile, switch times, successive application */
    Sequencer seq;
    int warned_grid;       /* the switch-time-inside-a-step warning was given */
} ModelState;
#endif
