/* The PulseSequencer's controller without FMI: the first move, successive application (Kim & Singh 2005,
 * Sec. 6) and the Coulomb-friction adaptation.
 *
 * The first move is designed from rest at the user's switch times (pulse_move.h, one scale). With successive
 * application, once mass 1 is at rest after a move (t >= its Tf, measured v1 == 0) the remaining error
 * target - x1 is compared with tol; if larger (and fewer than max_moves moves were made) the next move is
 * designed for it from the measured state (mass 2 at x2 - x1 with v2; mirrored for a negative error) by the
 * same procedure, over MOVE_SUCCESSIVE_SCALES switch-time scales. A refused move stops the sequence with a
 * warning and the last valid move stays published.
 *
 * Friction adaptation (adapt_fc): while mass 1 slides in the move's direction with no input (the coast),
 * the total momentum p = m1 v1 + m2 v2 obeys dp/dt = -sign fc exactly (Eq. 7: M theta'' = u - f), so two
 * samples (t_a, p_a), (t_b, p_b) of a coast give fc = sign (p_a - p_b)/(t_b - t_a); the estimate replaces the
 * model's fc before the next move is designed (and fs is raised to it if lower, keeping fs >= fc).
 *
 * Messages go to a callback (the glue forwards them to its logger). Plain data, no pointers: copying a
 * Sequencer snapshots it. Pure computation: no I/O, no allocation, no global state. */
#ifndef SEQUENCER_H
#define SEQUENCER_H

#include "pulse_move.h"

typedef enum { SEQ_LOG_EVENT = 0, SEQ_LOG_WARNING = 1, SEQ_LOG_ERROR = 2 } SeqLogLevel;

/* Receives every message of the sequencer; may be NULL. */
typedef void (*SeqLogFn)(void *ctx, SeqLogLevel level, const char *text);

#define SEQ_EDGE_EPS 1e-9 /* [s] a switch time within 1 ns of a communication point is on it */

typedef struct {
    MoveSettings move; /* the profile and its parameters */
    double d;          /* commanded displacement of the first move [m] */
    int successive;    /* apply further moves for the remaining error */
    int adapt_fc;      /* re-estimate fc from each coast */
    int max_moves;     /* largest number of moves, >= 1 */
    double tol;        /* stop when |target - x1| <= tol [m] */
} SequencerSettings;

/* The measured plant state (the PulseSequencer's inputs). */
typedef struct {
    double x1, v1, x2, v2; /* [m], [m/s], [m], [m/s] */
} MeasuredState;

typedef struct {
    PulsePlant plant; /* the design model; fc (and fs >= fc) re-estimated with adapt_fc */
    Move move;        /* the current move */
    double t_move;    /* its start time [s] */
    double sign;      /* its direction: +1 or -1 */
    double target;    /* absolute target [m] */
    double err;       /* error at the start of the current move [m] */
    int active;       /* a move is being applied */
    int moves;        /* moves designed so far */
    int done;         /* successive application finished */
    int status;       /* 0, or the design status of the last refusal */
    /* the coast samples of adapt_fc: (t [s], momentum [kg m/s]) */
    double t_a, p_a, t_b, p_b;
    int n_coast;
} Sequencer;

/* Validates the settings and designs the first move at time t from the measured state y (target
 * y->x1 + s->d). Returns 0, or nonzero with the reason logged at SEQ_LOG_ERROR (bad switch times, fs < fc,
 * no feasible design). An Eq. 44 violation played with compensation = none is accepted with a warning. */
int seq_start(Sequencer *q, const PulsePlant *p, const SequencerSettings *s, double t, const MeasuredState *y,
              SeqLogFn log, void *ctx);

/* At a communication point t with the measured state y: samples the coast (adapt_fc) and, with successive
 * application, starts the next move or finishes. */
void seq_update(Sequencer *q, const SequencerSettings *s, double t, const MeasuredState *y, SeqLogFn log,
                void *ctx);

/* The input to hold from the communication point t on [N] (0 when no move is active). */
double seq_input(const Sequencer *q, double t);

/* The next time event later than t (beyond SEQ_EDGE_EPS) [s]: the active move's pulse edges (and, for the
 * stiction profile, the compensation onset and samples), asked of the profile's own code; with successive
 * application also the end of the move, where the next one may start. HUGE_VAL if none. */
double seq_next_event_time(const Sequencer *q, const SequencerSettings *s, double t);

/* A switch time of the active move strictly inside the step (t, t + h) (beyond SEQ_EDGE_EPS), else NAN. */
double seq_edge_inside(const Sequencer *q, double t, double h);

#endif
