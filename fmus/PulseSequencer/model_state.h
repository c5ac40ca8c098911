/* PulseSequencer: the current move's design and the successive-application bookkeeping. */
#ifndef MODEL_STATE_H
#define MODEL_STATE_H
#include "pulse_design.h"
#include "stiction_design.h"
typedef struct {
    PulsePlant plant;
    PulseDesign pd;       /* three-pulse design of the current move */
    StictionDesign sd;    /* stiction-aware design of the current move */
    double T[4];          /* switch times of the current move, relative to its start [s] */
    double t_move;        /* start time of the current move [s] */
    double sign;          /* direction of the current move: +1 or -1 */
    double target;        /* absolute target [m] */
    double err;           /* error at the start of the current move [m] */
    int profile;          /* 0 three-pulse, 1 stiction, 2 manual */
    int active;           /* a move is being applied */
    int moves;
    int done;
    int status;
    int warned_grid;
} ModelState;
#endif
