/* The PulseSequencer's controller: first move, successive application, friction adaptation. See sequencer.h. */
#include "sequencer.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static void say(SeqLogFn log, void *ctx, SeqLogLevel level, const char *fmt, ...)
{
    char text[1200];
    va_list ap;
    if (!log) return;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log(ctx, level, text);
}

/* The feasible alternatives of the window, at logEvents. */
static void say_alternatives(const Move *m, int move_no, SeqLogFn log, void *ctx)
{
    if (m->alternatives[0])
        say(log, ctx, SEQ_LOG_EVENT, "move %d: kept %s (least Tf of %d feasible designs); alternatives: %s", move_no,
            m->message, m->candidates, m->alternatives);
}

int seq_start(Sequencer *q, const PulsePlant *p, const SequencerSettings *s, double t, const MeasuredState *y,
              SeqLogFn log, void *ctx)
{
    const double *T = s->move.T;
    memset(q, 0, sizeof *q);
    q->plant = *p;
    if (!(T[0] < T[1] && T[1] < T[2]) || (s->move.profile == PROFILE_STICTION && !(T[2] < T[3]))) {
        say(log, ctx, SEQ_LOG_ERROR,
            "switch times T1 = %g, T2 = %g, T3 = %g, T4 = %g s must satisfy 0 < T1 < T2 < T3 (< T4 for the stiction "
            "profile)", T[0], T[1], T[2], T[3]);
        return 1;
    }
    if (p->osc.fs < p->osc.fc) {
        say(log, ctx, SEQ_LOG_ERROR, "fs = %g N is out of range: must be >= fc = %g N", p->osc.fs, p->osc.fc);
        return 1;
    }
    q->t_move = t;
    q->sign = 1.0;
    q->target = y->x1 + s->d;
    q->err = s->d;
    q->moves = 1;
    q->status = move_design(&q->plant, &s->move, s->d, NULL, 1, &q->move);
    if (q->move.eq44_played) {
        say(log, ctx, SEQ_LOG_WARNING,
            "compensation = 0 although Eq. 44 fails: mass 1 will not stay stuck on [tau, T3] and the move ends with "
            "an error and residual vibration (Kim & Singh Fig. 13, 15): %s", q->move.sd.message);
    } else if (q->status != 0) {
        say(log, ctx, SEQ_LOG_ERROR, "no feasible design for d = %g m: %s (binding constraint: %s)", s->d,
            q->move.message, move_constraint_name(q->move.binding));
        return 1;
    }
    q->active = 1;
    say(log, ctx, SEQ_LOG_EVENT, "move 1: d = %.9g m, Tf = %.9g s", s->d, move_tf(&q->move));
    say_alternatives(&q->move, 1, log, ctx);
    return 0;
}

/* adapt_fc: sample the measured momentum during the coast (mass 1 sliding in the move's direction, no input). */
static void track_coast(Sequencer *q, const SequencerSettings *s, double t, const MeasuredState *y)
{
    if (!s->adapt_fc || !q->active || q->done) return;
    const double rel = t - q->t_move;
    if (rel < move_coast_start(&q->move) - SEQ_EDGE_EPS || !(q->sign * y->v1 > 0.0)) return;
    const double pm = q->plant.osc.m1 * y->v1 + q->plant.osc.m2 * y->v2;
    if (q->n_coast == 0) {
        q->t_a = t;
        q->p_a = pm;
        q->n_coast = 1;
    } else if (t > q->t_a && t > q->t_b) {
        q->t_b = t;
        q->p_b = pm;
        q->n_coast = 2;
    }
}

/* adapt_fc: fc from the coast samples, fc = sign (p_a - p_b) / (t_b - t_a) (exact while mass 1 slid). */
static void adapt_friction(Sequencer *q, const SequencerSettings *s, SeqLogFn log, void *ctx)
{
    if (!s->adapt_fc || q->n_coast < 2 || !(q->t_b > q->t_a)) return;
    const double fc = q->sign * (q->p_a - q->p_b) / (q->t_b - q->t_a);
    q->n_coast = 0;
    if (!isfinite(fc) || !(fc > 0.0)) {
        say(log, ctx, SEQ_LOG_WARNING, "adapt_fc: the coast gave no usable friction estimate (%g N); keeping fc = %g N",
            fc, q->plant.osc.fc);
        return;
    }
    say(log, ctx, SEQ_LOG_EVENT, "adapt_fc: fc = %.9g N estimated from the coast over [%.6g, %.6g] s (was %.9g N)", fc,
        q->t_a, q->t_b, q->plant.osc.fc);
    q->plant.osc.fc = fc;
    if (q->plant.osc.fs < fc) q->plant.osc.fs = fc; /* the model keeps fs >= fc */
}

/* Stops the sequence (error within tol, max_moves reached, or no feasible move). */
static void finish(Sequencer *q)
{
    q->done = 1;
    q->active = 0;
}

/* Successive application: at rest after the current move, design the next one for the remaining error. */
static void next_move(Sequencer *q, const SequencerSettings *s, double t, const MeasuredState *y, SeqLogFn log,
                      void *ctx)
{
    if (!s->successive || q->done) return;
    if (t < q->t_move + move_tf(&q->move) - SEQ_EDGE_EPS || y->v1 != 0.0) return;
    const double err = q->target - y->x1;
    q->err = err;
    if (fabs(err) <= s->tol) {
        finish(q);
        say(log, ctx, SEQ_LOG_EVENT, "t = %.9g s: error %.3g m within tol after %d moves", t, err, q->moves);
        return;
    }
    if (q->moves >= s->max_moves) {
        finish(q);
        say(log, ctx, SEQ_LOG_WARNING, "t = %.9g s: error %.3g m after max_moves = %d moves", t, err, q->moves);
        return;
    }
    adapt_friction(q, s, log, ctx);
    const double sg = err > 0.0 ? 1.0 : -1.0;
    const double x0[4] = {0.0, 0.0, sg * (y->x2 - y->x1), sg * y->v2}; /* mirrored for a negative error */
    Move next;
    const int st = move_design(&q->plant, &s->move, fabs(err), x0, MOVE_SUCCESSIVE_SCALES, &next);
    if (st != 0 && !next.eq44_played) {
        finish(q); /* the last valid move stays published */
        q->status = st;
        say(log, ctx, SEQ_LOG_WARNING,
            "t = %.9g s: no feasible move for the remaining error %.3g m, even with switch times scaled down: %s "
            "(binding constraint: %s)", t, err, next.message, move_constraint_name(next.binding));
        return;
    }
    if (next.eq44_played)
        say(log, ctx, SEQ_LOG_WARNING, "t = %.9g s: compensation = 0 although Eq. 44 fails: mass 1 will not stay stuck: %s",
            t, next.sd.message);
    q->move = next;
    q->status = st;
    q->moves += 1;
    q->n_coast = 0;
    q->t_move = t;
    q->sign = sg;
    q->active = 1;
    say(log, ctx, SEQ_LOG_EVENT, "t = %.9g s: move %d for error %.6g m (switch times x %g), Tf = %.6g s", t, q->moves,
        err, next.scale, move_tf(&next));
    say_alternatives(&next, q->moves, log, ctx);
}

void seq_update(Sequencer *q, const SequencerSettings *s, double t, const MeasuredState *y, SeqLogFn log,
                void *ctx)
{
    track_coast(q, s, t, y);
    next_move(q, s, t, y, log, ctx);
}

double seq_input(const Sequencer *q, double t)
{
    if (!q->active) return 0.0;
    const double u = q->sign * move_u(&q->move, t - q->t_move + SEQ_EDGE_EPS);
    return isfinite(u) ? u : 0.0;
}

double seq_edge_inside(const Sequencer *q, double t, double h)
{
    if (!q->active) return NAN;
    for (int i = 0; i < 4; ++i) {
        const double e = q->t_move + q->move.T[i];
        if (q->move.T[i] > 0.0 && e > t + SEQ_EDGE_EPS && e < t + h - SEQ_EDGE_EPS) return e;
    }
    return NAN;
}

double seq_next_event_time(const Sequencer *q, const SequencerSettings *s, double t)
{
    if (!q->active || q->done) return HUGE_VAL;
    const Move *m = &q->move;
    const double rel = t - q->t_move;
    double next = m->profile == PROFILE_STICTION ? stiction_profile_next_switch(&m->sd, rel, SEQ_EDGE_EPS)
                                                 : pulse_profile_next_switch(m->T[0], m->T[1], m->T[2], rel, SEQ_EDGE_EPS);
    if (s->successive) {
        const double tf = move_tf(m);
        if (tf > rel + SEQ_EDGE_EPS && tf < next) next = tf;
    }
    return isfinite(next) ? q->t_move + next : HUGE_VAL;
}
