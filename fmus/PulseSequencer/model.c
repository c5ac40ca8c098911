/* PulseSequencer glue: designs the pulse profile (pulse_design.h, stiction_design.h) at the end of
 * initialization and plays it; optional successive application (Kim & Singh 2005, Sec. 6), each later
 * move designed from the measured state (pulse_design_three_from). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"

#define EDGE_EPS 1e-9 /* [s] a switch time within 1 ns of a communication point is on it */
#define N_SCALES 16   /* successive moves: switch times x 1, 1/2, ..., 2^-15 */

static void read_plant(Instance *in) {
    PulsePlant *p = &in->s.plant;
    p->m1 = in->v[IX_m1];
    p->m2 = in->v[IX_m2];
    p->k = in->v[IX_k];
    p->fc = in->v[IX_fc];
    p->fs = in->v[IX_fs];
    p->u_max = in->v[IX_u_max];
}

/* Profile value at time t after the start of the current move [N] (positive direction). */
static double profile_u(const Instance *in, double t) {
    const ModelState *s = &in->s;
    const double *T = s->T;
    switch (s->profile) {
        case 0:
            return pulse_profile_u(&s->pd, T[0], T[1], T[2], t);
        case 1:
            return stiction_profile_u(&s->sd, t);
        default: {
            double a0 = in->v[IX_A0_set], a1 = in->v[IX_A1_set], a2 = in->v[IX_A2_set], a3 = in->v[IX_A3_set];
            if (t < 0.0) return 0.0;
            if (t < T[0]) return a0;
            if (t < T[1]) return a0 - a1;
            if (t < T[2]) return a0 - a1 + a2;
            return a0 - a1 + a2 - a3;
        }
    }
}

static double move_tf(const ModelState *s) {
    return s->profile == 0 ? s->pd.Tf : s->profile == 1 ? s->sd.Tf : s->T[2];
}

/* Outputs at communication point t [s]: u is the value held over the step that starts at t. */
static void publish(Instance *in, double t) {
    ModelState *s = &in->s;
    const double *A = s->profile == 0 ? s->pd.A : s->sd.A;
    double manual[4] = {in->v[IX_A0_set], in->v[IX_A1_set], in->v[IX_A2_set], in->v[IX_A3_set]};
    if (s->profile == 2) A = manual;
    in->v[IX_A0] = A[0];
    in->v[IX_A1] = A[1];
    in->v[IX_A2] = A[2];
    in->v[IX_A3] = A[3];
    in->v[IX_Tc] = s->profile == 0 ? s->pd.Tc : s->profile == 1 ? s->sd.Tc : 0.0;
    in->v[IX_Tf] = move_tf(s);
    in->v[IX_t_final] = s->t_move + move_tf(s);
    in->v[IX_tau] = s->profile == 1 ? s->sd.tau : -1.0;
    in->v[IX_cond] = s->profile == 0 ? s->pd.cond : 0.0;
    in->v[IX_v1_min] = s->profile == 0 ? s->pd.v1_min : 0.0;
    in->v[IX_target] = s->target;
    in->v[IX_error] = s->err;
    in->v[IX_status] = (double)s->status;
    in->v[IX_moves] = (double)s->moves;
    in->v[IX_done] = s->done ? 1.0 : 0.0;
    in->v[IX_fc_est] = s->plant.fc;
    double rel = t - s->t_move + EDGE_EPS;
    in->v[IX_u] = s->active ? s->sign * profile_u(in, rel) : 0.0;
    if (!isfinite(in->v[IX_u])) in->v[IX_u] = 0.0;
}

/* Eq. 44 violated with compensation = 0: the stiction design is complete and is played, with a warning. */
static int eq44_accepted(const Instance *in, int st) {
    return in->s.profile == 1 && st == SD_EQ44_VIOLATED && (int)in->v[IX_compensation] == SC_NONE;
}

/* Design a move of size dist > 0 from rest with switch times scale * (T1..T4). Returns 0 on success, else
 * the design status and the reason in msg (also for SD_EQ44_VIOLATED accepted by eq44_accepted). */
static int design(Instance *in, double dist, double scale, char *msg, size_t n) {
    ModelState *s = &in->s;
    for (int i = 0; i < 4; ++i) s->T[i] = scale * in->v[IX_T1 + i];
    if (s->profile == 0) {
        int st = (int)pulse_design_three(&s->plant, dist, s->T[0], s->T[1], s->T[2], in->v[IX_cond_max], &s->pd);
        if (st != PD_OK) snprintf(msg, n, "%s: %s", pulse_status_name((PulseStatus)st), s->pd.message);
        return st;
    }
    if (s->profile == 1) {
        StictionPlant sp = {s->plant.m1, s->plant.m2, s->plant.k, s->plant.fc, s->plant.fs, s->plant.u_max};
        int st = stiction_design(&sp, dist, s->T[0], s->T[1], s->T[2], s->T[3], in->v[IX_K_gain],
                                 (StictionCompensation)(int)in->v[IX_compensation], in->v[IX_Ts], &s->sd);
        if (st != SD_OK) snprintf(msg, n, "stiction design status %d: %s", st, s->sd.message);
        return st;
    }
    return 0;
}

/* The next three-pulse move of successive application, from the measured state: mass 1 at rest at x1,
 * mass 2 at x2 with v2; a negative error is mirrored (x -> -x). At every switch-time scale 1, 1/2, ...,
 * 2^-15 the paper's iteration, then its secant variant, then the global scan (PD_ITER_SCAN) are tried;
 * of the feasible designs the one with the least Tf is kept: the mis-estimated friction acts while mass 1
 * slides, so the shortest move leaves the least error. Returns 0 and the design in s->pd, s->T, *scale_out,
 * or the status of the most informative failure and its reason in msg: the necessary condition
 * |error| >= hypot(x2 - x1, v2/omega_s) if it is violated (no move with mass 1 sliding one way can remove
 * more vibration of mass 2 than it travels, pulse_design.c; then nothing is tried), else the scan's
 * verdict at the user's switch times. */
static int design_next(Instance *in, double err, double *scale_out, char *msg, size_t n) {
    ModelState *s = &in->s;
    const double sg = err > 0.0 ? 1.0 : -1.0, dist = fabs(err);
    const double psi = in->v[IX_x2] - in->v[IX_x1], ws = sqrt(s->plant.k / s->plant.m2);
    const double vib = hypot(psi, in->v[IX_v2] / ws);
    const double x0[4] = {0.0, 0.0, sg * psi, sg * in->v[IX_v2]};
    const PulseIteration methods[3] = {PD_ITER_PAPER, PD_ITER_SECANT, PD_ITER_SCAN};
    PulseIterOptions opt = pulse_default_options();
    PulseDesign trial, best;
    double T_best[3] = {0.0, 0.0, 0.0}, scale = 1.0, best_scale = 0.0;
    int found = 0, first_st = 0;
    char first_msg[300] = "";
    if (dist < vib) { /* no move with v1 >= 0 can succeed: do not search */
        snprintf(msg, n, "necessary condition violated: |error| = %.4g m < hypot(x2 - x1, v2/omega_s) = %.4g m "
                 "(x2 - x1 = %.4g m, v2 = %.4g m/s): mass 1 sliding one way cannot remove more vibration of mass 2 "
                 "than it travels (any input, any switch times)", dist, vib, psi, in->v[IX_v2]);
        return (int)PD_VELOCITY_NOT_POSITIVE;
    }
    for (int i = 0; i < N_SCALES; ++i, scale *= 0.5) {
        double T[3];
        for (int j = 0; j < 3; ++j) T[j] = scale * in->v[IX_T1 + j];
        for (int m = 0; m < 3; ++m) {
            opt.method = methods[m];
            int st = (int)pulse_design_three_from(&s->plant, dist, T[0], T[1], T[2], in->v[IX_cond_max], x0, &opt,
                                                  &trial);
            if (st == PD_OK) {
                if (!found || trial.Tf < best.Tf) {
                    best = trial;
                    best_scale = scale;
                    memcpy(T_best, T, sizeof T_best);
                }
                found = 1;
                break;
            }
            if (i == 0 && methods[m] == PD_ITER_SCAN) {
                first_st = st;
                snprintf(first_msg, sizeof first_msg, "%s: %s", pulse_status_name((PulseStatus)st), trial.message);
            }
        }
    }
    if (!found) {
        snprintf(msg, n, "at the given switch times (and none at x 2^-1 .. 2^-%d) %s", N_SCALES - 1, first_msg);
        return first_st != 0 ? first_st : (int)PD_NO_COAST_SOLUTION;
    }
    s->pd = best;
    for (int j = 0; j < 3; ++j) s->T[j] = T_best[j];
    s->T[3] = best_scale * in->v[IX_T4];
    *scale_out = best_scale;
    return 0;
}

FmuStatus model_exit_init(Instance *in) {
    ModelState *s = &in->s;
    read_plant(in);
    s->profile = (int)in->v[IX_profile];
    if (!(in->v[IX_T1] < in->v[IX_T2] && in->v[IX_T2] < in->v[IX_T3]) ||
        (s->profile == 1 && !(in->v[IX_T3] < in->v[IX_T4]))) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "exitInitializationMode: switch times T1 = %g, T2 = %g, T3 = %g, T4 = %g s must satisfy 0 < T1 < T2 < "
                "T3 (< T4 for the stiction profile)",
                in->v[IX_T1], in->v[IX_T2], in->v[IX_T3], in->v[IX_T4]);
        return FMU_ERROR;
    }
    if (in->v[IX_fs] < in->v[IX_fc]) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR,
                "exitInitializationMode: fs = %g N is out of range: must be >= fc = %g N", in->v[IX_fs], in->v[IX_fc]);
        return FMU_ERROR;
    }
    s->t_move = in->time;
    s->sign = 1.0;
    s->target = in->v[IX_x1] + in->v[IX_d];
    s->err = in->v[IX_d];
    s->moves = 1;
    s->done = 0;
    s->warned_grid = 0;
    s->n_coast = 0;
    char msg[300];
    s->status = design(in, in->v[IX_d], 1.0, msg, sizeof msg);
    if (eq44_accepted(in, s->status)) {
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "exitInitializationMode: compensation = 0 although Eq. 44 fails: mass 1 will not stay stuck on "
                "[tau, T3] and the move ends with an error and residual vibration (Kim & Singh Fig. 13, 15): %s",
                s->sd.message);
    } else if (s->status != 0) {
        fmu_log(in, FMU_ERROR, LOG_STATUS_ERROR, "exitInitializationMode: no feasible design for d = %g m: %s",
                in->v[IX_d], msg);
        return FMU_ERROR;
    }
    s->active = 1;
    fmu_log(in, FMU_OK, LOG_EVENTS, "move 1: d = %.9g m, Tf = %.9g s", in->v[IX_d], move_tf(s));
    publish(in, in->time);
    return FMU_OK;
}

/* Start of the coast of the current move, relative to its start [s]: after the last pulse. */
static double coast_start(const ModelState *s) { return s->profile == 1 ? s->T[3] : s->T[2]; }

/* adapt_fc: sample the measured momentum during the coast (mass 1 sliding in the move's direction, no input). */
static void track_coast(Instance *in) {
    ModelState *s = &in->s;
    if (!in->v[IX_adapt_fc] || !s->active || s->done) return;
    const double t = in->time, rel = t - s->t_move;
    if (rel < coast_start(s) - EDGE_EPS || !(s->sign * in->v[IX_v1] > 0.0)) return;
    const double p = s->plant.m1 * in->v[IX_v1] + s->plant.m2 * in->v[IX_v2];
    if (s->n_coast == 0) {
        s->t_a = t;
        s->p_a = p;
        s->n_coast = 1;
    } else if (t > s->t_a && t > s->t_b) {
        s->t_b = t;
        s->p_b = p;
        s->n_coast = 2;
    }
}

/* adapt_fc: fc from the coast samples, fc = sign (p_a - p_b) / (t_b - t_a) (exact while mass 1 slid). */
static void adapt_friction(Instance *in) {
    ModelState *s = &in->s;
    if (!in->v[IX_adapt_fc] || s->n_coast < 2 || !(s->t_b > s->t_a)) return;
    const double fc = s->sign * (s->p_a - s->p_b) / (s->t_b - s->t_a);
    s->n_coast = 0;
    if (!isfinite(fc) || !(fc > 0.0)) {
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING, "adapt_fc: the coast gave no usable friction estimate (%g N); "
                "keeping fc = %g N", fc, s->plant.fc);
        return;
    }
    fmu_log(in, FMU_OK, LOG_EVENTS, "adapt_fc: fc = %.9g N estimated from the coast over [%.6g, %.6g] s (was %.9g N)",
            fc, s->t_a, s->t_b, s->plant.fc);
    s->plant.fc = fc;
    if (s->plant.fs < fc) s->plant.fs = fc; /* the model keeps fs >= fc */
}

/* Successive application: at rest after the current move, design the next one for the remaining error. */
static void maybe_next_move(Instance *in) {
    ModelState *s = &in->s;
    if (!in->v[IX_successive] || s->done) return;
    double t = in->time;
    if (t < s->t_move + move_tf(s) - EDGE_EPS || in->v[IX_v1] != 0.0) return;
    double err = s->target - in->v[IX_x1];
    s->err = err;
    if (fabs(err) <= in->v[IX_tol]) {
        s->done = 1;
        s->active = 0;
        fmu_log(in, FMU_OK, LOG_EVENTS, "t = %.9g s: error %.3g m within tol after %d moves", t, err, s->moves);
        return;
    }
    if (s->moves >= (int)in->v[IX_max_moves]) {
        s->done = 1;
        s->active = 0;
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING, "t = %.9g s: error %.3g m after max_moves = %d moves", t, err,
                s->moves);
        return;
    }
    adapt_friction(in);
    char msg[600] = "";
    double scale = 1.0;
    int st = 1;
    const PulseDesign last_pd = s->pd; /* the last valid move stays published if no new one is feasible */
    const StictionDesign last_sd = s->sd;
    double last_T[4];
    for (int i = 0; i < 4; ++i) last_T[i] = s->T[i];
    if (s->profile == 0) {
        st = design_next(in, err, &scale, msg, sizeof msg);
    } else {
        /* the stiction-aware design (and the manual profile) assume a start at rest: the measured
         * vibration of mass 2 is not accounted for (documented) */
        char first[300] = "";
        for (int i = 0; i < N_SCALES && st != 0 && !eq44_accepted(in, st); ++i, scale *= 0.5) {
            st = design(in, fabs(err), scale, msg, sizeof msg);
            if (i == 0) snprintf(first, sizeof first, "%s", msg);
        }
        scale *= 2.0;
        if (st != 0 && !eq44_accepted(in, st)) snprintf(msg, sizeof msg, "at the given switch times %s", first);
    }
    if (st != 0 && !eq44_accepted(in, st)) {
        s->pd = last_pd;
        s->sd = last_sd;
        for (int i = 0; i < 4; ++i) s->T[i] = last_T[i];
        s->done = 1;
        s->active = 0;
        s->status = st;
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "t = %.9g s: no feasible move for the remaining error %.3g m, even with switch times scaled down: %s",
                t, err, msg);
        return;
    }
    if (eq44_accepted(in, st))
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "t = %.9g s: compensation = 0 although Eq. 44 fails: mass 1 will not stay stuck: %s", t, s->sd.message);
    s->status = st;
    s->moves += 1;
    s->n_coast = 0;
    s->t_move = t;
    s->sign = err > 0.0 ? 1.0 : -1.0;
    s->active = 1;
    fmu_log(in, FMU_OK, LOG_EVENTS, "t = %.9g s: move %d for error %.6g m (switch times x %g), Tf = %.6g s", t,
            s->moves, err, scale, move_tf(s));
}

FmuStatus model_eval_outputs(Instance *in) {
    track_coast(in);
    maybe_next_move(in);
    publish(in, in->time);
    return FMU_OK;
}

FmuStatus model_do_step(Instance *in, double t, double h) {
    ModelState *s = &in->s;
    track_coast(in);
    maybe_next_move(in);
    if (s->active && !s->warned_grid) {
        const double *edges = s->T;
        for (int i = 0; i < 4; ++i) {
            double e = s->t_move + edges[i];
            if (edges[i] > 0.0 && e > t + EDGE_EPS && e < t + h - EDGE_EPS) {
                fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                        "switch time %.9g s falls inside the communication step [%.9g, %.9g] s: the pulse edge moves "
                        "to the next communication point and the design's zero residual vibration is lost (use a "
                        "step that divides the switch times; warned once)",
                        e, t, t + h);
                s->warned_grid = 1;
                break;
            }
        }
    }
    publish(in, t + h); /* the value to hold from the next communication point on */
    return FMU_OK;
}

/* Time events of the current move: its pulse edges (and, for the stiction profile, the compensation onset and
 * samples), asked of the profile's own code; with successive application also the end of the move, where the
 * next one may start. */
double model_next_event_time(const Instance *in, double t) {
    const ModelState *s = &in->s;
    if (!s->active || s->done) return HUGE_VAL;
    const double rel = t - s->t_move;
    double next;
    if (s->profile == 1)
        next = stiction_profile_next_switch(&s->sd, rel, EDGE_EPS);
    else
        next = pulse_profile_next_switch(s->T[0], s->T[1], s->T[2], rel, EDGE_EPS);
    if (in->v[IX_successive]) {
        const double tf = move_tf(s);
        if (tf > rel + EDGE_EPS && tf < next) next = tf;
    }
    return isfinite(next) ? s->t_move + next : HUGE_VAL;
}

void model_rebind(Instance *in) { (void)in; }
