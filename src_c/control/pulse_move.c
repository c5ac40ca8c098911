/* One design procedure for every move: the search window, the rule and the refusal. See pulse_move.h. */
#include "pulse_move.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pd_internal.h" /* pd_msg_append: the message helper of the designs */

static const char *const METHOD_NAME[3] = {"paper", "secant", "scan"};

const char *move_constraint_name(MoveConstraint c)
{
    switch (c) {
    case MOVE_FEASIBLE: return "none";
    case MOVE_BAD_INPUT: return "bad input";
    case MOVE_U_MAX: return "u_max";
    case MOVE_V1_POSITIVE: return "v1 > 0";
    case MOVE_A0_ABOVE_FS: return "A0 > fs";
    case MOVE_MASS_RATIO: return "mass ratio";
    case MOVE_CONDITIONING: return "conditioning";
    case MOVE_NO_COAST_TIME: return "no coast time";
    case MOVE_VIBRATION: return "vibration bound";
    case MOVE_STICK: return "Eq. 44 stick";
    case MOVE_STOP_TIME: return "stop time tau";
    }
    return "unknown";
}

MoveConstraint move_constraint_of_pulse(const PulsePlant *p, const PulseDesign *d, double T3)
{
    switch (d->status) {
    case PD_OK: return MOVE_FEASIBLE;
    case PD_BAD_INPUT: return MOVE_BAD_INPUT;
    case PD_ILL_CONDITIONED: return MOVE_CONDITIONING;
    case PD_NO_COAST_SOLUTION:
    case PD_NO_CONVERGENCE: return MOVE_NO_COAST_TIME;
    case PD_A0_BELOW_STATIC: return MOVE_A0_ABOVE_FS;
    case PD_AMPLITUDE_ABOVE_MAX: return MOVE_U_MAX;
    case PD_VELOCITY_NOT_POSITIVE:
        /* in the coast v1 = fc g(Tf - t)/M, g(s) = s + (m2/m1) sin(omega s)/omega (Eq. 29), stays positive for
         * every coast only if m1/m2 > -min sin(x)/x (Eq. 31-32): below that no switch times can help */
        (void)T3;
        return p->osc.m1 / p->osc.m2 <= MOVE_MASS_RATIO_BOUND ? MOVE_MASS_RATIO : MOVE_V1_POSITIVE;
    }
    return MOVE_BAD_INPUT;
}

MoveConstraint move_constraint_of_stiction(const StictionDesign *d)
{
    switch (d->status) {
    case SD_OK: return MOVE_FEASIBLE;
    case SD_BAD_INPUT: return MOVE_BAD_INPUT;
    case SD_NO_CONVERGENCE: return MOVE_NO_COAST_TIME;
    case SD_TAU_OUT_OF_RANGE: return MOVE_STOP_TIME;
    case SD_AMPLITUDE_LIMIT: return MOVE_U_MAX;
    case SD_SINGULAR: return MOVE_CONDITIONING;
    case SD_INFEASIBLE:
        if (strstr(d->message, "break away")) return MOVE_A0_ABOVE_FS;
        if (strstr(d->message, "velocity reversal")) return MOVE_V1_POSITIVE;
        return MOVE_NO_COAST_TIME;
    case SD_EQ44_VIOLATED:
    case SD_COMPENSATION_INFEASIBLE: return MOVE_STICK;
    }
    return MOVE_BAD_INPUT;
}

/* The search's bookkeeping: the kept design and the verdicts a refusal quotes. */
typedef struct {
    int found;
    double best_tf, best_scale;
    const char *best_how;
    int verdict_paper; /* the paper's iteration converged at scale 1 to an infeasible design */
    int verdict_other; /* a verdict at scale 1 is recorded */
    char alternatives[sizeof ((Move *)0)->alternatives];
    Move *m;
} Search;

static void list_alternative(Search *sr, double scale, const char *how, double tf)
{
    pd_msg_append(sr->alternatives, sizeof sr->alternatives, "%sx %g %s Tf = %.9g s",
                  sr->alternatives[0] ? "; " : "", scale, how, tf);
}

/* A feasible candidate: the kept design found again (Tf within MOVE_TF_TIE) is ignored; else kept if its Tf is
 * the least so far (the one it replaces is listed), or listed. m->candidates counts distinct designs. */
static void consider(Search *sr, const Move *trial, const char *how)
{
    const double tf = move_tf(trial);
    if (sr->found && fabs(tf - sr->best_tf) <= MOVE_TF_TIE * sr->best_tf) return; /* the kept design again */
    sr->m->candidates += 1;
    if (sr->found && !(tf < sr->best_tf)) {
        list_alternative(sr, trial->scale, how, tf);
        return;
    }
    if (sr->found) list_alternative(sr, sr->best_scale, sr->best_how, sr->best_tf);
    {
        const int n = sr->m->candidates;
        *sr->m = *trial;
        sr->m->candidates = n;
    }
    snprintf(sr->m->message, sizeof sr->m->message, "%s at switch times x %g: Tf = %.9g s", how, trial->scale, tf);
    sr->best_tf = tf;
    sr->best_scale = trial->scale;
    sr->best_how = how;
    sr->found = 1;
}

/* The three-pulse profile at one scale: the paper's iteration, its secant variant, the scan. */
static void three_pulse_at(const PulsePlant *p, const MoveSettings *s, double d, const double x0[4], Search *sr,
                           Move *trial, int first_scale)
{
    const PulseIteration methods[3] = {PD_ITER_PAPER, PD_ITER_SECANT, PD_ITER_SCAN};
    PulseIterOptions opt = pulse_default_options();
    Move *m = sr->m;
    for (int k = 0; k < 3; ++k) {
        opt.method = methods[k];
        int st = (int)pulse_design_three_from(p, d, trial->T[0], trial->T[1], trial->T[2], s->cond_max, x0, &opt,
                                              &trial->pd);
        trial->status = st;
        if (st == PD_OK) {
            consider(sr, trial, METHOD_NAME[k]);
            continue;
        }
        if (!first_scale || sr->found) continue;
        /* the verdict quoted by a refusal: the paper's converged design, else the scan's */
        int converged = st == PD_A0_BELOW_STATIC || st == PD_AMPLITUDE_ABOVE_MAX || st == PD_VELOCITY_NOT_POSITIVE;
        if ((k == 0 && converged) || (k == 2 && !sr->verdict_paper) || st == PD_BAD_INPUT || st == PD_ILL_CONDITIONED) {
            if (k == 0 && converged) sr->verdict_paper = 1;
            sr->verdict_other = 1;
            m->status = st;
            m->binding = move_constraint_of_pulse(p, &trial->pd, trial->T[2]);
            m->pd = trial->pd;
            snprintf(m->message, sizeof m->message, "%s: %s", pulse_status_name((PulseStatus)st), trial->pd.message);
        }
        if (st == PD_BAD_INPUT || st == PD_ILL_CONDITIONED) break; /* the same for every method */
    }
}

/* The stiction-aware profile at one scale (Fig. 11). */
static void stiction_at(const PulsePlant *p, const MoveSettings *s, double d, const double x0[4], Search *sr,
                        Move *trial, int first_scale)
{
    Move *m = sr->m;
    int st = stiction_design_from(p, d, trial->T[0], trial->T[1], trial->T[2], trial->T[3], s->K_gain,
                                  s->compensation, s->Ts, x0, &trial->sd);
    trial->status = st;
    trial->eq44_played = st == SD_EQ44_VIOLATED && s->compensation == SC_NONE;
    if (st == SD_OK || trial->eq44_played) {
        consider(sr, trial, "Fig. 11");
        return;
    }
    if (first_scale && !sr->found) {
        sr->verdict_other = 1;
        m->status = st;
        m->binding = move_constraint_of_stiction(&trial->sd);
        m->sd = trial->sd;
        snprintf(m->message, sizeof m->message, "stiction design status %d: %s", st, trial->sd.message);
    }
}

int move_design(const PulsePlant *p, const MoveSettings *s, double d, const double x0[4], int n_scales, Move *m)
{
    Search sr;
    Move trial;
    double scale = 1.0;
    memset(m, 0, sizeof *m);
    memset(&sr, 0, sizeof sr);
    sr.best_tf = INFINITY;
    sr.m = m;
    m->profile = s->profile;
    m->scale = 1.0;
    for (int i = 0; i < 4; ++i) {
        m->T[i] = s->T[i];
        m->A_manual[i] = s->A_manual[i];
    }
    if (s->profile == PROFILE_MANUAL) {
        snprintf(m->message, sizeof m->message, "manual amplitudes");
        return 0;
    }
    if (x0 && p) { /* the necessary condition (pulse_design.c): no move with v1 >= 0 removes more vibration */
        const double psi = x0[2] - x0[0], ws = sqrt(p->osc.k / p->osc.m2), vib = hypot(psi, x0[3] / ws);
        if (d < vib) {
            m->status = (int)(s->profile == PROFILE_STICTION ? SD_INFEASIBLE : PD_VELOCITY_NOT_POSITIVE);
            m->binding = MOVE_VIBRATION;
            snprintf(m->message, sizeof m->message,
                     "necessary condition violated: |error| = %.4g m < hypot(x2 - x1, v2/omega_s) = %.4g m "
                     "(x2 - x1 = %.4g m, v2 = %.4g m/s): mass 1 sliding one way cannot remove more vibration of "
                     "mass 2 than it travels (any input, any switch times)", d, vib, psi, x0[3]);
            return m->status;
        }
    }
    for (int i = 0; i < n_scales; ++i, scale *= 0.5) {
        trial = *m;
        trial.scale = scale;
        trial.alternatives[0] = '\0';
        for (int j = 0; j < 4; ++j) trial.T[j] = scale * s->T[j];
        if (s->profile == PROFILE_STICTION)
            stiction_at(p, s, d, x0, &sr, &trial, i == 0);
        else
            three_pulse_at(p, s, d, x0, &sr, &trial, i == 0);
        if (i == 0 && !sr.found && (m->binding == MOVE_BAD_INPUT)) break; /* no scale repairs a bad parameter */
    }
    if (sr.found) {
        m->status = m->eq44_played ? (int)SD_EQ44_VIOLATED : 0;
        m->binding = MOVE_FEASIBLE;
        memcpy(m->alternatives, sr.alternatives, sizeof m->alternatives);
        return m->status;
    }
    if (!sr.verdict_other) {
        m->status = (int)(s->profile == PROFILE_STICTION ? SD_INFEASIBLE : PD_NO_COAST_SOLUTION);
        m->binding = MOVE_NO_COAST_TIME;
        snprintf(m->message, sizeof m->message, "no design found in the search window");
    }
    if (n_scales > 1) {
        char why[sizeof m->message];
        memcpy(why, m->message, sizeof why);
        m->message[0] = '\0';
        pd_msg_append(m->message, sizeof m->message, "at the given switch times (and none at x 2^-1 .. 2^-%d) %s",
                      n_scales - 1, why);
    }
    return m->status;
}

double move_tf(const Move *m)
{
    switch (m->profile) {
    case PROFILE_THREE_PULSE: return m->pd.Tf;
    case PROFILE_STICTION: return m->sd.Tf;
    case PROFILE_MANUAL: return m->T[2];
    }
    return m->T[2];
}

double move_coast_start(const Move *m) { return m->profile == PROFILE_STICTION ? m->T[3] : m->T[2]; }

double move_u(const Move *m, double t)
{
    const double *T = m->T, *a = m->A_manual;
    switch (m->profile) {
    case PROFILE_THREE_PULSE: return pulse_profile_u(&m->pd, T[0], T[1], T[2], t);
    case PROFILE_STICTION: return stiction_profile_u(&m->sd, t);
    case PROFILE_MANUAL:
        if (t < 0.0) return 0.0;
        if (t < T[0]) return a[0];
        if (t < T[1]) return a[0] - a[1];
        if (t < T[2]) return a[0] - a[1] + a[2];
        return a[0] - a[1] + a[2] - a[3];
    }
    return 0.0;
}

MoveSummary move_summary(const Move *m)
{
    MoveSummary s = {{0.0, 0.0, 0.0, 0.0}, 0.0, move_tf(m), -1.0, 0.0, 0.0};
    const double *A = m->A_manual;
    switch (m->profile) {
    case PROFILE_THREE_PULSE:
        A = m->pd.A;
        s.Tc = m->pd.Tc;
        s.cond = m->pd.cond;
        s.v1_min = m->pd.v1_min;
        break;
    case PROFILE_STICTION:
        A = m->sd.A;
        s.Tc = m->sd.Tc;
        s.tau = m->sd.tau;
        break;
    case PROFILE_MANUAL: break;
    }
    for (int i = 0; i < 4; ++i) s.A[i] = A[i];
    return s;
}
