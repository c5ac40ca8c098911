/* The master's fixed-step loop in C (see native_loop.h for the semantics). No allocation, no globals:
 * everything lives in the caller's plan and output buffer. */
#include "native_loop.h"

#include <math.h>

#define FMX_WARNING 1 /* fmi2Warning == fmi3Warning; anything above fails, as fmpy's wrappers do */

static int fail(fmx_error *err, int kind, int status, int where, int index, int64_t n, double t, double value) {
    err->kind = kind;
    err->status = status;
    err->where = where;
    err->index = index;
    err->n = n;
    err->t = t;
    err->value = value;
    return -1;
}

/* Get one variable as a double (Integer and Boolean converted), as Slave.get does. Returns the FMI status,
 * or -1 if the slave lacks the entry point. */
static int get_value(const fmx_slave *s, const fmx_var *v, double *out) {
    int st;
    if (s->fmi_version == 2) {
        const unsigned int vr = (unsigned int)v->vr;
        if (v->type == FMX_REAL) {
            if (s->get_real2 == NULL) return -1;
            return s->get_real2(s->component, &vr, 1, out);
        }
        int iv = 0;
        if (v->type == FMX_INTEGER) {
            if (s->get_int2 == NULL) return -1;
            st = s->get_int2(s->component, &vr, 1, &iv);
            *out = (double)iv;
        } else {
            if (s->get_bool2 == NULL) return -1;
            st = s->get_bool2(s->component, &vr, 1, &iv);
            *out = iv ? 1.0 : 0.0;
        }
        return st;
    }
    const uint32_t vr = v->vr;
    if (v->type == FMX_REAL) {
        if (s->get_f64 == NULL) return -1;
        return s->get_f64(s->component, &vr, 1, out, 1);
    }
    if (v->type == FMX_INTEGER) {
        int32_t iv = 0;
        if (s->get_i32 == NULL) return -1;
        st = s->get_i32(s->component, &vr, 1, &iv, 1);
        *out = (double)iv;
        return st;
    }
    bool bv = false;
    if (s->get_bool3 == NULL) return -1;
    st = s->get_bool3(s->component, &vr, 1, &bv, 1);
    *out = bv ? 1.0 : 0.0;
    return st;
}

/* Set one variable from a double, with Slave.set's checks: a Real must be finite, an Integer integral;
 * a Boolean is value != 0. Returns the FMI status, -1 without the entry point, or -(10 + kind) when the
 * value is refused before any call. */
static int set_value(const fmx_slave *s, const fmx_var *v, double value) {
    if (v->type == FMX_REAL) {
        if (!isfinite(value)) return -(10 + FMX_NOT_FINITE);
    } else if (v->type == FMX_INTEGER) {
        if (!isfinite(value) || value != floor(value) || value < -2147483648.0 || value > 2147483647.0)
            return -(10 + FMX_NOT_INTEGER);
    }
    if (s->fmi_version == 2) {
        const unsigned int vr = (unsigned int)v->vr;
        if (v->type == FMX_REAL) {
            if (s->set_real2 == NULL) return -1;
            return s->set_real2(s->component, &vr, 1, &value);
        }
        const int iv = v->type == FMX_INTEGER ? (int)value : (value != 0.0 ? 1 : 0);
        fmx2_set_int_fn f = v->type == FMX_INTEGER ? s->set_int2 : s->set_bool2;
        if (f == NULL) return -1;
        return f(s->component, &vr, 1, &iv);
    }
    const uint32_t vr = v->vr;
    if (v->type == FMX_REAL) {
        if (s->set_f64 == NULL) return -1;
        return s->set_f64(s->component, &vr, 1, &value, 1);
    }
    if (v->type == FMX_INTEGER) {
        const int32_t iv = (int32_t)value;
        if (s->set_i32 == NULL) return -1;
        return s->set_i32(s->component, &vr, 1, &iv, 1);
    }
    const bool bv = value != 0.0;
    if (s->set_bool3 == NULL) return -1;
    return s->set_bool3(s->component, &vr, 1, &bv, 1);
}

static int do_step(const fmx_slave *s, double t, double h) {
    if (s->fmi_version == 2) {
        if (s->do_step2 == NULL) return -1;
        return s->do_step2(s->component, t, h, 1);
    }
    if (s->do_step3 == NULL) return -1;
    bool event = false, terminate = false, early = false;
    double last = t;
    /* the reference master ignores these flags too: a CS FMU without event mode steps on */
    return s->do_step3(s->component, t, h, true, &event, &terminate, &early, &last);
}

/* Event Mode calls of one slave (FMI 3.0): 1 enterEventMode, 3 enterStepMode. */
static int event_call(const fmx_slave *s, int which) {
    fmx_instance_fn f = which == 1 ? s->enter_event3 : s->enter_step3;
    return f == NULL ? -1 : f(s->component);
}

/* One updateDiscreteStates: *need, and *next (HUGE_VAL if no time event is defined). */
static int update_discrete(const fmx_slave *s, int *need, int *terminate, double *next) {
    if (s->update3 == NULL) return -1;
    bool nu = false, term = false, nom = false, val = false, defined = false;
    double te = 0.0;
    const int st = s->update3(s->component, &nu, &term, &nom, &val, &defined, &te);
    *need = nu ? 1 : 0;
    *terminate = term ? 1 : 0;
    *next = defined ? te : HUGE_VAL;
    return st;
}

static double event_tol(const fmx_plan *p, double t) { return p->event_tol * (fabs(t) > 1.0 ? fabs(t) : 1.0); }

static int check_var(const fmx_plan *p, const fmx_var *v) {
    return v->slave >= 0 && v->slave < p->n_slaves && v->type >= FMX_REAL && v->type <= FMX_BOOLEAN;
}

static int check_link(const fmx_plan *p, const fmx_link *ln) {
    return check_var(p, &ln->dst) && (ln->signal >= 0 ? ln->signal < p->n_signals : check_var(p, &ln->src));
}

static int check_plan(const fmx_plan *p, fmx_error *err) {
    if (p->n_steps < 0 || p->n_rows < 1 || p->times == NULL || p->record_at == NULL ||
        (p->n_steps > 0 && p->steps == NULL) ||
        (p->coupling != FMX_GAUSS_SEIDEL && p->coupling != FMX_JACOBI) ||
        (p->coupling == FMX_JACOBI && p->n_links > 0 && p->scratch == NULL) ||
        (p->n_signals > 0 && p->signal_values == NULL) ||
        (p->n_event > 0 && (p->event_slaves == NULL || p->next_event == NULL)))
        return fail(err, FMX_BAD_PLAN, 0, FMX_AT_NONE, -1, 0, 0.0, 0.0);
    for (int i = 0; i < p->n_event; ++i)
        if (p->event_slaves[i] < 0 || p->event_slaves[i] >= p->n_slaves || !p->slaves[p->event_slaves[i]].event_mode)
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_EVENT, i, 0, p->times[0], 0.0);
    /* increasing from >= 0 up to <= n_steps: the branch-free pass of the common (valid) plan, then the row */
    const int64_t *at = p->record_at;
    int bad = at[0] < 0 || at[p->n_rows - 1] > p->n_steps;
    for (int64_t r = 1; r < p->n_rows; ++r) bad |= at[r] <= at[r - 1];
    for (int64_t r = 0; bad && r < p->n_rows; ++r)
        if (at[r] < 0 || at[r] > p->n_steps || (r > 0 && at[r] <= at[r - 1]))
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_RECORD, -1, r, 0.0, 0.0);
    for (int i = 0; i < p->n_slaves; ++i) {
        const int v = p->slaves[i].fmi_version;
        if ((v != 2 && v != 3) || p->slaves[i].component == NULL)
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_DO_STEP, i, 0, p->times[0], 0.0);
    }
    for (int i = 0; i < p->n_links; ++i)
        if (!check_link(p, &p->links[i])) return fail(err, FMX_BAD_PLAN, 0, FMX_AT_LINK_SET, i, 0, p->times[0], 0.0);
    for (int i = 0; i < p->n_record; ++i)
        if (!check_var(p, &p->record[i]))
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_RECORD, i, 0, p->times[0], 0.0);
    for (int i = 0; i < p->n_step; ++i)
        if (p->step_order[i] < 0 || p->step_order[i] >= p->n_slaves)
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_DO_STEP, i, 0, p->times[0], 0.0);
    return 0;
}

/* The source value of a link at t in [times[n], times[n+1]): a signal's tabulated value plus its slope times
 * t - times[n], or a get. Returns the get's status. */
static int link_source(const fmx_plan *p, const fmx_link *ln, int64_t n, double t, double *val) {
    if (ln->signal >= 0) {
        const int64_t at = (int64_t)ln->signal * (p->n_steps + 1) + n;
        *val = p->signal_slopes == NULL ? p->signal_values[at]
                                        : p->signal_values[at] + p->signal_slopes[at] * (t - p->times[n]);
        return 0;
    }
    return get_value(&p->slaves[ln->src.slave], &ln->src, val);
}

/* A status from get_value / set_value / do_step turned into an error record; 0 if the call succeeded. */
static int check_status(int st, fmx_error *err, int where, int index, int64_t n, double t, double value) {
    if (st >= 0 && st <= FMX_WARNING) return 0;
    if (st <= -10) return fail(err, -st - 10, 0, where, index, n, t, value);
    if (st < 0) return fail(err, FMX_BAD_PLAN, 0, where, index, n, t, value);
    return fail(err, FMX_FMI_STATUS, st, where, index, n, t, value);
}

/* Gauss-Seidel: get and set link by link. Jacobi: every source into scratch, then every set. */
static int propagate(const fmx_plan *p, int64_t n, double t, fmx_error *err) {
    const int jacobi = p->coupling == FMX_JACOBI;
    for (int i = 0; i < p->n_links; ++i) {
        double val = 0.0;
        if (check_status(link_source(p, &p->links[i], n, t, &val), err, FMX_AT_LINK_GET, i, n, t, 0.0) != 0)
            return -1;
        if (jacobi) {
            p->scratch[i] = val;
        } else if (check_status(set_value(&p->slaves[p->links[i].dst.slave], &p->links[i].dst, val), err,
                                FMX_AT_LINK_SET, i, n, t, val) != 0) {
            return -1;
        }
    }
    if (jacobi)
        for (int i = 0; i < p->n_links; ++i) {
            const double val = p->scratch[i];
            if (check_status(set_value(&p->slaves[p->links[i].dst.slave], &p->links[i].dst, val), err,
                             FMX_AT_LINK_SET, i, n, t, val) != 0)
                return -1;
        }
    return 0;
}

/* Settle the discrete states of the event slaves ev[0 .. n_ev) at point n, time t (FMI 3.0 Event Mode): rounds
 * of updateDiscreteStates, slave by slave in order, until none needs another, the links set again between
 * rounds if relink; a round that still needs one after FMX_MAX_EVENT_ITERATIONS rounds fails. Then every one of
 * them enters Step Mode, and *te (if not NULL) becomes the least of their next time events. One rule for the
 * initialisation (one slave at a time, as Slave.exit_init) and for the loop's event points (plan.py), the
 * rule of frictionfmu.fmu.settle, which the fmpy master uses for both (and whose message a failure gets). */
static int settle(const fmx_plan *p, const int *ev, int n_ev, int relink, int64_t n, double t, double *te,
                  fmx_error *err) {
    for (int round = 1;; ++round) {
        int any = 0;
        for (int i = 0; i < n_ev; ++i) {
            const int k = ev[i];
            int need = 0, term = 0;
            if (check_status(update_discrete(&p->slaves[k], &need, &term, &p->next_event[k]), err, FMX_AT_EVENT, k,
                             n, t, 2.0) != 0)
                return -1;
            if (term) return fail(err, FMX_BAD_PLAN, 0, FMX_AT_EVENT, k, n, t, 5.0);
            any |= need;
        }
        if (!any) break;
        if (round >= FMX_MAX_EVENT_ITERATIONS)
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_EVENT, n_ev == 1 ? ev[0] : -1, n, t, 4.0);
        if (relink && propagate(p, n, t, err) != 0) return -1;
    }
    if (relink && p->coupling != FMX_JACOBI && propagate(p, n, t, err) != 0) return -1;
    double least = HUGE_VAL;
    for (int i = 0; i < n_ev; ++i) {
        const int k = ev[i];
        if (check_status(event_call(&p->slaves[k], 3), err, FMX_AT_EVENT, k, n, t, 3.0) != 0) return -1;
        if (p->next_event[k] < least) least = p->next_event[k];
    }
    if (te != NULL) *te = least;
    return 0;
}

/* --- the fixed-step loop of the common plan shape ------------------------------------------------------------
 * No cut (no event slaves stepped to their time events, no signal breakpoints), no signals, every link and
 * every recorded variable Real, every slave of one FMI version, at most FAST_MAX links, recorded variables and
 * stepped slaves: the plan precompiled onto the stack as flat arrays of (function, component, vr), then the
 * loop of fmx_run's docstring with nothing left to decide per call. The same calls with the same arguments in
 * the same order as the general loop below (which runs every other plan), so the results are the same bits;
 * an error is reported through check_status with the same place, index and value. */
#define FAST_MAX 32

typedef struct {
    void *c;
    fmx2_get_real_fn get2;
    fmx3_get_f64_fn get3;
    unsigned int vr;
} fast_get;

typedef struct {
    fast_get src;
    void *c;
    fmx2_set_real_fn set2;
    fmx3_set_f64_fn set3;
    unsigned int vr;
} fast_link;

typedef struct {
    void *c;
    fmx2_do_step_fn step2;
    fmx3_do_step_fn step3;
    int slave;
} fast_step;

typedef struct {
    int version, jacobi, n_links, n_record, n_step;
    fast_link links[FAST_MAX];
    fast_get record[FAST_MAX];
    fast_step step[FAST_MAX];
} fast_plan;

static int fast_var(const fmx_plan *p, const fmx_var *v, int version, fast_get *g) {
    const fmx_slave *s = &p->slaves[v->slave];
    g->c = s->component;
    g->get2 = s->get_real2;
    g->get3 = s->get_f64;
    g->vr = (unsigned int)v->vr;
    return v->type == FMX_REAL && s->fmi_version == version && (version == 2 ? g->get2 != NULL : g->get3 != NULL);
}

/* Precompile a checked plan; 0 if it is not of the common shape (the general loop runs it). */
static int fast_compile(const fmx_plan *p, fast_plan *f) {
    if ((p->cut && p->n_event > 0) || p->record_events || p->n_slaves < 1 || p->n_links > FAST_MAX ||
        p->n_record > FAST_MAX || p->n_step > FAST_MAX || p->record_at[p->n_rows - 1] != p->n_steps)
        return 0;
    const int version = p->slaves[0].fmi_version;
    f->version = version;
    f->jacobi = p->coupling == FMX_JACOBI;
    f->n_links = p->n_links;
    f->n_record = p->n_record;
    f->n_step = p->n_step;
    for (int i = 0; i < p->n_links; ++i) {
        const fmx_link *ln = &p->links[i];
        fast_link *fl = &f->links[i];
        if (ln->signal >= 0 || !fast_var(p, &ln->src, version, &fl->src)) return 0;
        const fmx_slave *d = &p->slaves[ln->dst.slave];
        fl->c = d->component;
        fl->set2 = d->set_real2;
        fl->set3 = d->set_f64;
        fl->vr = (unsigned int)ln->dst.vr;
        if (ln->dst.type != FMX_REAL || d->fmi_version != version || (version == 2 ? !fl->set2 : !fl->set3))
            return 0;
    }
    for (int i = 0; i < p->n_record; ++i)
        if (!fast_var(p, &p->record[i], version, &f->record[i])) return 0;
    for (int i = 0; i < p->n_step; ++i) {
        const fmx_slave *s = &p->slaves[p->step_order[i]];
        fast_step *fs = &f->step[i];
        fs->c = s->component;
        fs->step2 = s->do_step2;
        fs->step3 = s->do_step3;
        fs->slave = p->step_order[i];
        if (s->fmi_version != version || (version == 2 ? !fs->step2 : !fs->step3)) return 0;
    }
    return 1;
}

#if defined(__GNUC__)
#define FAST_INLINE __attribute__((always_inline)) inline
#else
#define FAST_INLINE inline
#endif

/* The calls themselves. The value reference goes in as a copy on the stack, as an importer passes it: the FMU
 * gets no pointer into the fast_plan, so the compiler may keep the plan's fields in registers across calls. */
static FAST_INLINE int fast_get_call(const fast_get *g, int version, double *out) {
    const unsigned int vr = g->vr;
    if (version == 2) return g->get2(g->c, &vr, 1, out);
    const uint32_t vr3 = vr;
    return g->get3(g->c, &vr3, 1, out, 1);
}

static FAST_INLINE int fast_set_call(const fast_link *fl, int version, double value) {
    const unsigned int vr = fl->vr;
    if (version == 2) return fl->set2(fl->c, &vr, 1, &value);
    const uint32_t vr3 = vr;
    return fl->set3(fl->c, &vr3, 1, &value, 1);
}

static FAST_INLINE int fast_step_call(const fast_step *fs, int version, double t, double h) {
    if (version == 2) return fs->step2(fs->c, t, h, 1);
    bool event = false, terminate = false, early = false;
    double last = t;
    return fs->step3(fs->c, t, h, true, &event, &terminate, &early, &last);
}

/* A status above Warning, or a refusal (negative), ends the loop with check_status's error record. */
#define FAST_FAILED(st) ((unsigned)(st) > (unsigned)FMX_WARNING)

static FAST_INLINE int fast_set_checked(const fast_link *fl, int version, int i, int64_t n, double t, double val,
                                        fmx_error *err) {
    const int st = isfinite(val) ? fast_set_call(fl, version, val) : -(10 + FMX_NOT_FINITE);
    return FAST_FAILED(st) ? check_status(st, err, FMX_AT_LINK_SET, i, n, t, val) : 0;
}

/* The loop; version and jacobi are constants in each copy below. The last point is always recorded
 * (fast_compile), so the loop ends right after its row. */
static FAST_INLINE int64_t fast_run(const fmx_plan *p, const fast_plan *f, const int version, const int jacobi,
                                    double *out, fmx_error *err) {
    double scratch[FAST_MAX];
    const double *const times = p->times, *const steps = p->steps;
    const int64_t *const record_at = p->record_at;
    const int64_t n_steps = p->n_steps;
    const fast_link *const links = f->links, *const links_end = f->links + f->n_links;
    const fast_get *const record = f->record, *const record_end = f->record + f->n_record;
    const fast_step *const stepped = f->step, *const stepped_end = f->step + f->n_step;
    const int64_t cols = 1 + f->n_record;
    int64_t row = 0, next_rec = record_at[0];
    for (int64_t n = 0;; ++n) {
        const double t = times[n];
        double *sc = scratch;
        for (const fast_link *fl = links; fl != links_end; ++fl) {
            double val;
            const int st = fast_get_call(&fl->src, version, &val);
            if (FAST_FAILED(st)) return check_status(st, err, FMX_AT_LINK_GET, (int)(fl - links), n, t, 0.0);
            if (jacobi)
                *sc++ = val;
            else if (fast_set_checked(fl, version, (int)(fl - links), n, t, val, err) != 0)
                return -1;
        }
        if (jacobi)
            for (const fast_link *fl = links; fl != links_end; ++fl)
                if (fast_set_checked(fl, version, (int)(fl - links), n, t, scratch[fl - links], err) != 0) return -1;
        if (n == next_rec) {
            out[0] = t;
            double *o = out + 1;
            for (const fast_get *g = record; g != record_end; ++g, ++o) {
                const int st = fast_get_call(g, version, o);
                if (FAST_FAILED(st)) return check_status(st, err, FMX_AT_RECORD, (int)(g - record), n, t, 0.0);
            }
            if (n == n_steps) return row + 1;
            out += cols;
            next_rec = record_at[++row];
        }
        const double h = steps[n];
        for (const fast_step *fs = stepped; fs != stepped_end; ++fs) {
            const int st = fast_step_call(fs, version, t, h);
            if (FAST_FAILED(st)) return check_status(st, err, FMX_AT_DO_STEP, fs->slave, n, t, h);
        }
    }
}

/* One copy of the loop per FMI version and coupling, each with its constants folded in. */
static int64_t fast_run_gs2(const fmx_plan *p, const fast_plan *f, double *out, fmx_error *err) {
    return fast_run(p, f, 2, 0, out, err);
}

static int64_t fast_run_jacobi2(const fmx_plan *p, const fast_plan *f, double *out, fmx_error *err) {
    return fast_run(p, f, 2, 1, out, err);
}

static int64_t fast_run_gs3(const fmx_plan *p, const fast_plan *f, double *out, fmx_error *err) {
    return fast_run(p, f, 3, 0, out, err);
}

static int64_t fast_run_jacobi3(const fmx_plan *p, const fast_plan *f, double *out, fmx_error *err) {
    return fast_run(p, f, 3, 1, out, err);
}

static int64_t fast_dispatch(const fmx_plan *p, const fast_plan *f, double *out, fmx_error *err) {
    if (f->version == 2) return f->jacobi ? fast_run_jacobi2(p, f, out, err) : fast_run_gs2(p, f, out, err);
    return f->jacobi ? fast_run_jacobi3(p, f, out, err) : fast_run_gs3(p, f, out, err);
}

int64_t fmx_run(const fmx_plan *p, double *out, fmx_error *err) {
    err->kind = FMX_OK;
    if (check_plan(p, err) != 0) return -1;
    fast_plan fast;
    if (fast_compile(p, &fast)) return fast_dispatch(p, &fast, out, err);
    const int64_t cols = 1 + p->n_record;
    const int n_ev = p->cut ? p->n_event : 0;
    double te = HUGE_VAL;
    for (int i = 0; i < n_ev; ++i)
        if (p->next_event[p->event_slaves[i]] < te) te = p->next_event[p->event_slaves[i]];
    int64_t row = 0, grid_rows = 0, n = 0;
    const int64_t cap = p->record_events && p->n_cap > p->n_rows ? p->n_cap : p->n_rows;
    double t = p->times[0];
    int on_grid = 1, at_event = 0;
    for (;;) {
        if (at_event)
            for (int i = 0; i < n_ev; ++i) {
                const int k = p->event_slaves[i];
                if (check_status(event_call(&p->slaves[k], 1), err, FMX_AT_EVENT, k, n, t, 1.0) != 0) return -1;
            }
        if (propagate(p, n, t, err) != 0) return -1;
        if (at_event && settle(p, p->event_slaves, p->n_event, 1, n, t, &te, err) != 0) return -1;
        const int grid_row = on_grid && grid_rows < p->n_rows && p->record_at[grid_rows] == n;
        if (grid_row || (p->record_events && at_event && !on_grid)) {
            if (row >= cap) return -2;
            double *r = out + row * cols;
            r[0] = t;
            for (int k = 0; k < p->n_record; ++k) {
                const fmx_var *v = &p->record[k];
                if (check_status(get_value(&p->slaves[v->slave], v, &r[1 + k]), err, FMX_AT_RECORD, k, n, t, 0.0) !=
                    0)
                    return -1;
            }
            ++row;
            grid_rows += grid_row;
        }
        if (on_grid && n == p->n_steps) break;
        const double grid = p->times[n + 1];
        double t_next;
        int on_next;
        if (te < grid - event_tol(p, grid)) {
            t_next = te;
            on_next = 0;
            at_event = 1;
        } else {
            t_next = grid;
            on_next = 1;
            at_event = fabs(te - grid) <= event_tol(p, grid);
        }
        const double h = (on_grid && on_next) ? p->steps[n] : t_next - t;
        for (int i = 0; i < p->n_step; ++i) {
            const int k = p->step_order[i];
            if (check_status(do_step(&p->slaves[k], t, h), err, FMX_AT_DO_STEP, k, n, t, h) != 0) return -1;
        }
        if (on_next) ++n;
        t = t_next;
        on_grid = on_next;
    }
    return row;
}

static int call1(fmx_instance_fn f, void *c) { return f == NULL ? -1 : f(c); }

static int enter_init(const fmx_slave *s, const fmx_init_plan *ip, double t0, int *where) {
    if (s->fmi_version == 2) {
        *where = FMX_AT_SETUP;
        if (s->setup2 == NULL) return -1;
        const int st = s->setup2(s->component, 0, 0.0, t0, ip->has_stop ? 1 : 0, ip->has_stop ? ip->t_stop : 0.0);
        if (st < 0 || st > FMX_WARNING) return st;
        *where = FMX_AT_ENTER_INIT;
        return call1(s->enter_init2, s->component);
    }
    *where = FMX_AT_ENTER_INIT;
    if (s->enter_init3 == NULL) return -1;
    return s->enter_init3(s->component, false, 0.0, t0, ip->has_stop != 0, ip->has_stop ? ip->t_stop : 0.0);
}

int fmx_initialise(const fmx_plan *p, const fmx_init_plan *ip, fmx_error *err) {
    err->kind = FMX_OK;
    if (p->times == NULL || (p->n_signals > 0 && p->signal_values == NULL))
        return fail(err, FMX_BAD_PLAN, 0, FMX_AT_NONE, -1, 0, 0.0, 0.0);
    const double t0 = p->times[0];
    for (int k = 0; k < ip->n_order; ++k)
        if (ip->order[k] < 0 || ip->order[k] >= p->n_slaves)
            return fail(err, FMX_BAD_PLAN, 0, FMX_AT_RESET, k, 0, t0, 0.0);
    for (int i = 0; i < ip->start_first[ip->n_order]; ++i)
        if (!check_var(p, &ip->starts[i])) return fail(err, FMX_BAD_PLAN, 0, FMX_AT_START, i, 0, t0, 0.0);
    for (int i = 0; i < ip->link_first[ip->n_order]; ++i)
        if (!check_link(p, &ip->links[i])) return fail(err, FMX_BAD_PLAN, 0, FMX_AT_INIT_LINK, i, 0, t0, 0.0);
    if (ip->do_reset)
        for (int k = 0; k < ip->n_order; ++k) {
            const int j = ip->order[k];
            if (check_status(call1(p->slaves[j].reset, p->slaves[j].component), err, FMX_AT_RESET, j, 0, t0, 0.0))
                return -1;
        }
    for (int k = 0; k < ip->n_order; ++k) {
        const fmx_slave *s = &p->slaves[ip->order[k]];
        for (int i = ip->start_first[k]; i < ip->start_first[k + 1]; ++i) {
            const fmx_var *v = &ip->starts[i];
            const double value = ip->start_values[i];
            if (check_status(set_value(&p->slaves[v->slave], v, value), err, FMX_AT_START, i, 0, t0, value))
                return -1;
        }
        int where = FMX_AT_SETUP;
        const int st = enter_init(s, ip, t0, &where);
        if (check_status(st, err, where, ip->order[k], 0, t0, 0.0)) return -1;
    }
    for (int k = 0; k < ip->n_order; ++k) {
        const int j = ip->order[k];
        for (int i = ip->link_first[k]; i < ip->link_first[k + 1]; ++i) {
            const fmx_link *ln = &ip->links[i];
            double val = 0.0;
            /* FMI: outputs are available in Initialization Mode; a failing get is the FMU's error */
            if (check_status(link_source(p, ln, 0, t0, &val), err, FMX_AT_INIT_GET, i, 0, t0, 0.0)) return -1;
            if (check_status(set_value(&p->slaves[ln->dst.slave], &ln->dst, val), err, FMX_AT_INIT_LINK, i, 0, t0,
                             val))
                return -1;
        }
        if (check_status(call1(p->slaves[j].exit_init, p->slaves[j].component), err, FMX_AT_EXIT_INIT, j, 0, t0, 0.0))
            return -1;
        if (p->slaves[j].event_mode) { /* as Slave.exit_init: settle the discrete states, then Step Mode */
            if (p->next_event == NULL) return fail(err, FMX_BAD_PLAN, 0, FMX_AT_EVENT, j, 0, t0, 0.0);
            if (settle(p, &ip->order[k], 1, 0, 0, t0, NULL, err) != 0) return -1;
        }
    }
    return 0;
}

int fmx_step_only(const fmx_slave *s, double t0, double h, int64_t n_steps, fmx_error *err) {
    err->kind = FMX_OK;
    for (int64_t n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (check_status(do_step(s, t, h), err, FMX_AT_DO_STEP, 0, n, t, h) != 0) return -1;
    }
    return 0;
}
