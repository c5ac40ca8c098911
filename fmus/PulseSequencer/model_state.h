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
    /* coast of the current move, for adapt_fc: two samples (t [s], momentum m1 v1 + m2 v2 [kg m/s]) taken while
     * mass 1 slides with no input; their slope is -sign * fc exactly (Eq. 7: M theta'' = u - f) */
    double t_a, p_a, t_b, p_b;
    int n_coast;
} ModelState;
#endif
