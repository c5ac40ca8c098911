/* PulseSequencer glue: binds the variables to the controller core (src_c/control/sequencer.h), which designs
 * the first move when initialization ends and, with successive application, each later move from the
 * measured state (Kim & Singh 2005, Sec. 3-7). */
#include <math.h>

#include "fmu_model.h"

/* The plant model and the settings, from the parameters (all fixed: read once). */
static void read_settings(Instance *in) {
    ModelState *s = &in->s;
    const double *v = in->v;
    const FloatingOscillatorParams osc = {.m1 = v[IX_m1], .m2 = v[IX_m2], .k = v[IX_k], .fc = v[IX_fc], .fs = v[IX_fs]};
    s->plant.osc = osc;
    s->plant.u_max = v[IX_u_max];
    MoveSettings *m = &s->set.move;
    m->profile = (ProfileKind)(int)v[IX_profile];
    for (int i = 0; i < 4; ++i) {
        m->T[i] = v[IX_T1 + i];
        m->A_manual[i] = v[IX_A0_set + i];
    }
    m->cond_max = v[IX_cond_max];
    m->K_gain = v[IX_K_gain];
    m->compensation = (StictionCompensation)(int)v[IX_compensation];
    m->Ts = v[IX_Ts];
    s->set.d = v[IX_d];
    s->set.successive = v[IX_successive] != 0.0;
    s->set.adapt_fc = v[IX_adapt_fc] != 0.0;
    s->set.max_moves = (int)v[IX_max_moves];
    s->set.tol = v[IX_tol];
}

static MeasuredState measured(const Instance *in) {
    const MeasuredState y = {in->v[IX_x1], in->v[IX_v1], in->v[IX_x2], in->v[IX_v2]};
    return y;
}

/* The core's messages, to the FMU logger: ctx is {instance, prefix}. */
typedef struct {
    Instance *in;
    const char *where;
} LogTo;

static void forward_log(void *ctx, SeqLogLevel level, const char *text) {
    const LogTo *to = ctx;
    static const FmuStatus status[3] = {FMU_OK, FMU_WARNING, FMU_ERROR};
    static const LogCategory cat[3] = {LOG_EVENTS, LOG_STATUS_WARNING, LOG_STATUS_ERROR};
    fmu_log(to->in, status[level], cat[level], "%s%s", to->where, text);
}

/* Outputs at communication point t [s]: u is the value held over the step that starts at t. */
static void publish(Instance *in, double t) {
    const Sequencer *q = &in->s.seq;
    const MoveSummary m = move_summary(&q->move);
    for (int i = 0; i < 4; ++i) in->v[IX_A0 + i] = m.A[i];
    in->v[IX_Tc] = m.Tc;
    in->v[IX_Tf] = m.Tf;
    in->v[IX_t_final] = q->t_move + m.Tf;
    in->v[IX_tau] = m.tau;
    in->v[IX_cond] = m.cond;
    in->v[IX_v1_min] = m.v1_min;
    in->v[IX_target] = q->target;
    in->v[IX_error] = q->err;
    in->v[IX_status] = (double)q->status;
    in->v[IX_moves] = (double)q->moves;
    in->v[IX_done] = q->done ? 1.0 : 0.0;
    in->v[IX_fc_est] = q->plant.osc.fc;
    in->v[IX_u] = seq_input(q, t);
}

FmuStatus model_exit_init(Instance *in) {
    LogTo to = {in, "exitInitializationMode: "};
    const MeasuredState y = measured(in);
    read_settings(in);
    in->s.warned_grid = 0;
    if (seq_start(&in->s.seq, &in->s.plant, &in->s.set, in->time, &y, forward_log, &to) != 0) return FMU_ERROR;
    publish(in, in->time);
    return FMU_OK;
}

FmuStatus model_eval_outputs(Instance *in) {
    LogTo to = {in, ""};
    const MeasuredState y = measured(in);
    seq_update(&in->s.seq, &in->s.set, in->time, &y, forward_log, &to);
    publish(in, in->time);
    return FMU_OK;
}

FmuStatus model_do_step(Instance *in, double t, double h) {
    LogTo to = {in, ""};
    const MeasuredState y = measured(in);
    seq_update(&in->s.seq, &in->s.set, in->time, &y, forward_log, &to);
    const double e = seq_edge_inside(&in->s.seq, t, h);
    if (!in->s.warned_grid && !isnan(e)) {
        fmu_log(in, FMU_WARNING, LOG_STATUS_WARNING,
                "switch time %.9g s falls inside the communication step [%.9g, %.9g] s: the pulse edge moves to the "
                "next communication point and the design's zero residual vibration is lost (use a step that divides "
                "the switch times; warned once)", e, t, t + h);
        in->s.warned_grid = 1;
    }
    publish(in, t + h); /* the value to hold from the next communication point on */
    return FMU_OK;
}

/* Time events of the current move (pulse edges, compensation onset and samples, end of move): the core's. */
double model_next_event_time(const Instance *in, double t) { return seq_next_event_time(&in->s.seq, &in->s.set, t); }

void model_rebind(Instance *in) { (void)in; }
