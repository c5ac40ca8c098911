/* The floor of the FMI layer (issue 18): a minimal plain-C importer that loads the built FMU binaries with
 * dlopen and drives them with nothing but the FMI calls themselves (no recording buffers beyond one row, no
 * plan, no Python). `make bench` (benchmarks/bench_floor.py) compiles and runs it.
 *
 * What it measures, each the best of `repeat` runs of `steps` iterations (h = 1e-4 s), in CPU time:
 *   macro      the Budai & Kovacs point-A loop per macro step: GetReal(plant x), SetReal(ctrl x),
 *              GetReal(ctrl u), SetReal(plant u), DoStep(ctrl), DoStep(plant); every run from a reset
 *   macro_rec  the same plus the three values the native loop records each step (plant x, plant v, ctrl u)
 *   get_plant_x, set_ctrl_x, set_get_ctrl (SetReal ctrl x then GetReal ctrl u: the get evaluates the
 *              controller's outputs), set_plant_u: one call kind alone, per call
 *   step_ctrl  the controller's doStep with a constant input; step_slide FrictionMass sliding without
 *              events; step_integ the Integrator benchmark FMU; step_osc FloatingOscillator without events
 *   copy       a plain function call that copies one double through a pointer (the get/set baseline)
 *   native_rec the native loop (tools/frictionfmu/native_loop.c, compiled into this program) running the
 *              macro_rec loop on the same instances: fmx_run with the plan of frictionfmu.native for it (two
 *              Real links, the three recorded values every point, one row each into a buffer), without the
 *              Python side; its final plant x must be macro's to the bit
 * mode=cg runs every loop once through the w_* wrappers below, for callgrind's per-call instruction counts
 * (and macro_rec and native_rec whole, for their instructions per macro step).
 *
 * Arguments are key=value: fmi=2|3 steps=N repeat=R mode=time|cg, and for each instance
 * C in {plant, ctrl, slide, integ, osc}: C=<shared library> C.token=<instantiation token>
 * C.start=<vr>:<value>,... ; vr.plant.x= vr.plant.v= vr.plant.u= vr.plant.events= vr.ctrl.x= vr.ctrl.u=
 * vr.slide.events= vr.osc.events=. Prints one JSON object. */
#define _POSIX_C_SOURCE 200809L
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi_load.h"
#include "native_loop.h"

#define H 1e-4
#define MAX_ARGS 64
#define MAX_STARTS 32
#define NOINLINE __attribute__((noinline))

typedef struct {
    const char *role;
    void *lib;
    void *c; /* fmi2Component or fmi3Instance */
    const char *token;
    unsigned start_vr[MAX_STARTS];
    double start_val[MAX_STARTS];
    int n_start;
    FmiApi api; /* the FMI functions of the library (tests/c/fmi_load.h) */
} Fmu;

typedef struct {
    int fmi;
    Fmu plant, ctrl, slide, integ, osc;
    unsigned vr_plant_x, vr_plant_v, vr_plant_u, vr_plant_events, vr_ctrl_x, vr_ctrl_u, vr_slide_events,
        vr_osc_events;
} Bench;

static void die(const char *what, const char *detail) {
    fprintf(stderr, "floor: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(2);
}

static void log2cb(fmi2ComponentEnvironment env, fmi2String name, fmi2Status st, fmi2String cat, fmi2String msg,
                   ...) {
    (void)env;
    if (st >= fmi2Warning) fprintf(stderr, "floor: [%s] %s: %s\n", name, cat, msg);
}

static void log3cb(fmi3InstanceEnvironment env, fmi3Status st, fmi3String cat, fmi3String msg) {
    (void)env;
    if (st >= fmi3Warning) fprintf(stderr, "floor: %s: %s\n", cat, msg);
}

static void check(int st, const Fmu *f, const char *what) {
    if (st > 1) {
        fprintf(stderr, "floor: %s failed on %s with status %d\n", what, f->role, st);
        exit(3);
    }
}

static void load(Bench *b, Fmu *f, const char *path) {
    f->lib = fmi_lib_open(path);
    if (f->lib == NULL) die("dlopen", fmi_lib_error());
    if (fmi_api_load(&f->api, f->lib, b->fmi, "floor", path) != 0) exit(2);
}

static inline int get1(int fmi, const Fmu *f, unsigned vr, double *out) {
    if (fmi == 2) return f->api.get_real2(f->c, &vr, 1, out);
    const fmi3ValueReference r = vr;
    return f->api.get_real3(f->c, &r, 1, out, 1);
}

static inline int set1(int fmi, const Fmu *f, unsigned vr, double value) {
    if (fmi == 2) return f->api.set_real2(f->c, &vr, 1, &value);
    const fmi3ValueReference r = vr;
    return f->api.set_real3(f->c, &r, 1, &value, 1);
}

static inline int step1(int fmi, const Fmu *f, double t) {
    if (fmi == 2) return f->api.do_step2(f->c, t, H, fmi2True);
    bool event = false, term = false, early = false;
    double last = t;
    return f->api.do_step3(f->c, t, H, true, &event, &term, &early, &last);
}

static int get_int(int fmi, const Fmu *f, unsigned vr) {
    if (fmi == 2) {
        fmi2Integer v = 0;
        check(f->api.get_int2(f->c, &vr, 1, &v), f, "fmi2GetInteger");
        return v;
    }
    const fmi3ValueReference r = vr;
    fmi3Int32 v = 0;
    check(f->api.get_int3(f->c, &r, 1, &v, 1), f, "fmi3GetInt32");
    return v;
}

/* Instantiate (or reset) and initialise at t = 0 with the instance's start values. */
static void start(Bench *b, Fmu *f) {
    const int fmi = b->fmi;
    if (f->c == NULL && fmi == 2) {
        static const fmi2CallbackFunctions cb = {log2cb, calloc, free, NULL, NULL};
        f->c = f->api.instantiate2(f->role, fmi2CoSimulation, f->token, "file:///tmp", &cb, fmi2False, fmi2False);
    } else if (f->c == NULL) {
        f->c = f->api.instantiate3(f->role, f->token, "/tmp/", false, false, false, false, NULL, 0, NULL, log3cb,
                                   NULL);
    } else {
        check(fmi == 2 ? f->api.reset2(f->c) : f->api.reset3(f->c), f, "reset");
    }
    if (f->c == NULL) die("instantiate failed", f->role);
    for (int i = 0; i < f->n_start; ++i) check(set1(fmi, f, f->start_vr[i], f->start_val[i]), f, "start value");
    if (fmi == 2) {
        check(f->api.setup2(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), f, "fmi2SetupExperiment");
        check(f->api.enter2(f->c), f, "fmi2EnterInitializationMode");
    } else {
        check(f->api.enter3(f->c, false, 0.0, 0.0, false, 0.0), f, "fmi3EnterInitializationMode");
    }
    check(fmi == 2 ? f->api.exit2(f->c) : f->api.exit3(f->c), f, "exitInitializationMode");
}

/* --- the wrappers callgrind attributes instructions to (mode=cg); one per call kind --- */

NOINLINE static void w_copy(void (*volatile *fn)(const double *, double *), const double *a, double *b) {
    (*fn)(a, b);
}
NOINLINE static int w_get_plant_x(const Bench *b, double *x) { return get1(b->fmi, &b->plant, b->vr_plant_x, x); }
NOINLINE static int w_set_ctrl_x(const Bench *b, double x) { return set1(b->fmi, &b->ctrl, b->vr_ctrl_x, x); }
NOINLINE static int w_get_ctrl_u(const Bench *b, double *u) { return get1(b->fmi, &b->ctrl, b->vr_ctrl_u, u); }
NOINLINE static int w_set_plant_u(const Bench *b, double u) { return set1(b->fmi, &b->plant, b->vr_plant_u, u); }
NOINLINE static int w_step_ctrl(const Bench *b, double t) { return step1(b->fmi, &b->ctrl, t); }
NOINLINE static int w_step_plant(const Bench *b, double t) { return step1(b->fmi, &b->plant, t); }
NOINLINE static int w_step_slide(const Bench *b, double t) { return step1(b->fmi, &b->slide, t); }
NOINLINE static int w_step_integ(const Bench *b, double t) { return step1(b->fmi, &b->integ, t); }
NOINLINE static int w_step_osc(const Bench *b, double t) { return step1(b->fmi, &b->osc, t); }

/* The native loop's plan for the macro_rec loop: plant = slave 0, ctrl = slave 1; links plant x -> ctrl x,
 * ctrl u -> plant u (Gauss-Seidel, in that order); recorded plant x, plant v, ctrl u at every point; doSteps
 * ctrl then plant. The arrays are the caller's (steps + 1 points). */
typedef struct {
    fmx_slave slaves[2];
    fmx_link links[2];
    fmx_var record[3];
    int order[2];
    double scratch[2];
    fmx_plan plan;
} Native;

static void native_slave(const Bench *b, const Fmu *f, fmx_slave *s) {
    memset(s, 0, sizeof *s);
    s->fmi_version = b->fmi;
    s->component = f->c;
    typedef void (*any_fn)(void); /* the FMI types return enums, the loop's int: cast through void (*)(void) */
    if (b->fmi == 2) {
        s->get_real2 = (fmx2_get_real_fn)(any_fn)f->api.get_real2;
        s->set_real2 = (fmx2_set_real_fn)(any_fn)f->api.set_real2;
        s->do_step2 = (fmx2_do_step_fn)(any_fn)f->api.do_step2;
    } else {
        s->get_f64 = (fmx3_get_f64_fn)(any_fn)f->api.get_real3;
        s->set_f64 = (fmx3_set_f64_fn)(any_fn)f->api.set_real3;
        s->do_step3 = (fmx3_do_step_fn)(any_fn)f->api.do_step3;
    }
}

static void native_plan(const Bench *b, Native *nv, long steps, double *times, double *hs, int64_t *record_at) {
    memset(nv, 0, sizeof *nv);
    native_slave(b, &b->plant, &nv->slaves[0]);
    native_slave(b, &b->ctrl, &nv->slaves[1]);
    const fmx_var px = {0, b->vr_plant_x, FMX_REAL}, pv = {0, b->vr_plant_v, FMX_REAL},
                  pu = {0, b->vr_plant_u, FMX_REAL}, cx = {1, b->vr_ctrl_x, FMX_REAL}, cu = {1, b->vr_ctrl_u, FMX_REAL};
    nv->links[0] = (fmx_link){px, -1, cx};
    nv->links[1] = (fmx_link){cu, -1, pu};
    nv->record[0] = px;
    nv->record[1] = pv;
    nv->record[2] = cu;
    nv->order[0] = 1;
    nv->order[1] = 0;
    for (long n = 0; n <= steps; ++n) {
        times[n] = (double)n * H;
        record_at[n] = n;
        if (n < steps) hs[n] = H;
    }
    fmx_plan *p = &nv->plan;
    p->n_slaves = 2;
    p->slaves = nv->slaves;
    p->n_links = 2;
    p->links = nv->links;
    p->coupling = FMX_GAUSS_SEIDEL;
    p->scratch = nv->scratch;
    p->n_record = 3;
    p->record = nv->record;
    p->n_step = 2;
    p->step_order = nv->order;
    p->n_steps = steps;
    p->times = times;
    p->steps = hs;
    p->n_rows = steps + 1;
    p->record_at = record_at;
    p->n_cap = steps + 1;
}

NOINLINE static void w_native_rec(const fmx_plan *p, double *out) {
    fmx_error err;
    if (fmx_run(p, out, &err) != p->n_rows) {
        fprintf(stderr, "floor: the native loop failed (kind %d, status %d, where %d, index %d, n %lld)\n", err.kind,
                err.status, err.where, err.index, (long long)err.n);
        exit(3);
    }
}

/* The plain function call of the get/set baseline (called through a volatile pointer, as dlsym'd calls are). */
NOINLINE static void copy_double(const double *src, double *dst) { *dst = *src; }

/* CPU time of this process [s]: on a machine shared with other work, wall time would count preemptions. */
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The coupled macro step; `cg` selects the wrappers (constant at each call site, so the timed loop has none). */
static inline void macro_loop(const Bench *b, long steps, int rec, int cg, double *row) {
    const int fmi = b->fmi;
    double x = 0.0, u = 0.0;
    for (long n = 0; n < steps; ++n) {
        const double t = (double)n * H;
        if (cg) {
            check(w_get_plant_x(b, &x), &b->plant, "get plant x");
            check(w_set_ctrl_x(b, x), &b->ctrl, "set ctrl x");
            check(w_get_ctrl_u(b, &u), &b->ctrl, "get ctrl u");
            check(w_set_plant_u(b, u), &b->plant, "set plant u");
        } else {
            check(get1(fmi, &b->plant, b->vr_plant_x, &x), &b->plant, "get plant x");
            check(set1(fmi, &b->ctrl, b->vr_ctrl_x, x), &b->ctrl, "set ctrl x");
            check(get1(fmi, &b->ctrl, b->vr_ctrl_u, &u), &b->ctrl, "get ctrl u");
            check(set1(fmi, &b->plant, b->vr_plant_u, u), &b->plant, "set plant u");
        }
        if (rec) {
            row[0] = t;
            check(get1(fmi, &b->plant, b->vr_plant_x, &row[1]), &b->plant, "record plant x");
            check(get1(fmi, &b->plant, b->vr_plant_v, &row[2]), &b->plant, "record plant v");
            check(get1(fmi, &b->ctrl, b->vr_ctrl_u, &row[3]), &b->ctrl, "record ctrl u");
        }
        if (cg) {
            check(w_step_ctrl(b, t), &b->ctrl, "doStep ctrl");
            check(w_step_plant(b, t), &b->plant, "doStep plant");
        } else {
            check(step1(fmi, &b->ctrl, t), &b->ctrl, "doStep ctrl");
            check(step1(fmi, &b->plant, t), &b->plant, "doStep plant");
        }
    }
}

NOINLINE static void w_macro_rec(const Bench *b, long steps, double *row) { macro_loop(b, steps, 1, 0, row); }

typedef struct {
    double macro, macro_rec, native_rec, get_plant_x, set_ctrl_x, set_get_ctrl, set_plant_u, step_ctrl, step_slide, step_integ,
        step_osc, copy;
} Times;

/* Best time per iteration [ns] of `repeat` runs of `steps` iterations of one call kind. */
enum { K_GET_PLANT_X, K_SET_CTRL_X, K_SET_GET_CTRL, K_SET_PLANT_U, K_STEP_CTRL, K_STEP_SLIDE, K_STEP_INTEG, K_STEP_OSC,
       K_COPY };

static void one_kind(const Bench *b, int kind, long steps, int cg, double *t_cont) {
    const int fmi = b->fmi;
    double x = 0.0, u = 0.0, t = *t_cont;
    void (*volatile fn)(const double *, double *) = copy_double;
    for (long n = 0; n < steps; ++n) {
        const double xn = 1e-3 * (double)(n & 1023);
        switch (kind) {
            case K_GET_PLANT_X: check(cg ? w_get_plant_x(b, &x) : get1(fmi, &b->plant, b->vr_plant_x, &x),
                                      &b->plant, "get"); break;
            case K_SET_CTRL_X: check(cg ? w_set_ctrl_x(b, xn) : set1(fmi, &b->ctrl, b->vr_ctrl_x, xn), &b->ctrl,
                                     "set"); break;
            case K_SET_GET_CTRL:
                check(set1(fmi, &b->ctrl, b->vr_ctrl_x, xn), &b->ctrl, "set");
                check(cg ? w_get_ctrl_u(b, &u) : get1(fmi, &b->ctrl, b->vr_ctrl_u, &u), &b->ctrl, "get");
                break;
            case K_SET_PLANT_U: check(cg ? w_set_plant_u(b, xn) : set1(fmi, &b->plant, b->vr_plant_u, xn), &b->plant,
                                      "set"); break;
            case K_STEP_CTRL: check(cg ? w_step_ctrl(b, t) : step1(fmi, &b->ctrl, t), &b->ctrl, "doStep"); break;
            case K_STEP_SLIDE: check(cg ? w_step_slide(b, t) : step1(fmi, &b->slide, t), &b->slide, "doStep"); break;
            case K_STEP_INTEG: check(cg ? w_step_integ(b, t) : step1(fmi, &b->integ, t), &b->integ, "doStep"); break;
            case K_STEP_OSC: check(cg ? w_step_osc(b, t) : step1(fmi, &b->osc, t), &b->osc, "doStep"); break;
            default:
                if (cg)
                    w_copy(&fn, &xn, &x);
                else
                    fn(&xn, &x);
                break;
        }
        if (kind >= K_STEP_CTRL && kind <= K_STEP_OSC) t = (double)(n + 1) * H + *t_cont;
    }
    if (kind >= K_STEP_CTRL && kind <= K_STEP_OSC) *t_cont = t;
    if (x != x || u != u) die("a NaN came back", NULL);
}

static double time_kind(const Bench *b, int kind, long steps, int repeat, double *t_cont) {
    double best = 1e300;
    for (int r = 0; r < repeat; ++r) {
        const double t0 = now();
        one_kind(b, kind, steps, 0, t_cont);
        const double dt = now() - t0;
        if (dt < best) best = dt;
    }
    return best / (double)steps * 1e9;
}

static double time_macro(Bench *b, long steps, int repeat, int rec, double *x_end) {
    double best = 1e300, row[4];
    for (int r = 0; r < repeat; ++r) {
        start(b, &b->plant);
        start(b, &b->ctrl);
        const double t0 = now();
        macro_loop(b, steps, rec, 0, row);
        const double dt = now() - t0;
        if (dt < best) best = dt;
        check(get1(b->fmi, &b->plant, b->vr_plant_x, x_end), &b->plant, "final x");
    }
    return best / (double)steps * 1e9;
}

/* Best time per macro step [ns] of the native loop on the macro_rec plan (from a fresh start each run). */
static double time_native(Bench *b, long steps, int repeat, const fmx_plan *p, double *out, double *x_end) {
    double best = 1e300;
    for (int r = 0; r < repeat; ++r) {
        start(b, &b->plant);
        start(b, &b->ctrl);
        const double t0 = now();
        w_native_rec(p, out);
        const double dt = now() - t0;
        if (dt < best) best = dt;
        check(get1(b->fmi, &b->plant, b->vr_plant_x, x_end), &b->plant, "final x");
    }
    return best / (double)steps * 1e9;
}

static void parse_starts(Fmu *f, const char *list) {
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *tok = strtok(buf, ","); tok != NULL; tok = strtok(NULL, ",")) {
        if (f->n_start >= MAX_STARTS) die("too many start values for", f->role);
        char *colon = strchr(tok, ':');
        if (colon == NULL) die("start value is not vr:value", tok);
        *colon = '\0';
        f->start_vr[f->n_start] = (unsigned)strtoul(tok, NULL, 10);
        f->start_val[f->n_start] = strtod(colon + 1, NULL);
        f->n_start++;
    }
}

int main(int argc, char **argv) {
    Bench b;
    memset(&b, 0, sizeof b);
    b.fmi = 2;
    long steps = 20000;
    int repeat = 7, cg = 0;
    Fmu *fmus[] = {&b.plant, &b.ctrl, &b.slide, &b.integ, &b.osc};
    const char *roles[] = {"plant", "ctrl", "slide", "integ", "osc"};
    const char *paths[5] = {NULL, NULL, NULL, NULL, NULL};
    struct {
        const char *key;
        unsigned *vr;
    } vrs[] = {{"vr.plant.x", &b.vr_plant_x},         {"vr.plant.v", &b.vr_plant_v},
               {"vr.plant.u", &b.vr_plant_u},         {"vr.plant.events", &b.vr_plant_events},
               {"vr.ctrl.x", &b.vr_ctrl_x},           {"vr.ctrl.u", &b.vr_ctrl_u},
               {"vr.slide.events", &b.vr_slide_events}, {"vr.osc.events", &b.vr_osc_events}};
    for (int k = 0; k < 5; ++k) fmus[k]->role = roles[k];
    for (int i = 1; i < argc && i < MAX_ARGS; ++i) {
        char *eq = strchr(argv[i], '=');
        if (eq == NULL) die("argument is not key=value", argv[i]);
        *eq = '\0';
        const char *key = argv[i], *val = eq + 1;
        int used = 0;
        if (strcmp(key, "fmi") == 0) b.fmi = atoi(val), used = 1;
        if (strcmp(key, "steps") == 0) steps = atol(val), used = 1;
        if (strcmp(key, "repeat") == 0) repeat = atoi(val), used = 1;
        if (strcmp(key, "mode") == 0) cg = strcmp(val, "cg") == 0, used = 1;
        for (int k = 0; k < 5; ++k) {
            char name[64];
            if (strcmp(key, roles[k]) == 0) paths[k] = val, used = 1;
            snprintf(name, sizeof name, "%s.token", roles[k]);
            if (strcmp(key, name) == 0) fmus[k]->token = val, used = 1;
            snprintf(name, sizeof name, "%s.start", roles[k]);
            if (strcmp(key, name) == 0) parse_starts(fmus[k], val), used = 1;
        }
        for (size_t k = 0; k < sizeof vrs / sizeof vrs[0]; ++k)
            if (strcmp(key, vrs[k].key) == 0) *vrs[k].vr = (unsigned)strtoul(val, NULL, 10), used = 1;
        if (!used) die("unknown argument", key);
    }
    if (b.fmi != 2 && b.fmi != 3) die("fmi must be 2 or 3", NULL);
    if (steps < 1 || repeat < 1) die("steps and repeat must be >= 1", NULL);
    for (int k = 0; k < 5; ++k) {
        if (paths[k] == NULL || fmus[k]->token == NULL) die("missing library or token for", roles[k]);
        load(&b, fmus[k], paths[k]);
        start(&b, fmus[k]);
    }
    double *times = malloc(sizeof(double) * (size_t)(steps + 1)), *hs = malloc(sizeof(double) * (size_t)steps);
    int64_t *record_at = malloc(sizeof(int64_t) * (size_t)(steps + 1));
    double *out = calloc((size_t)(steps + 1) * 4, sizeof(double));
    if (times == NULL || hs == NULL || record_at == NULL || out == NULL) die("out of memory", NULL);
    Native nv;
    native_plan(&b, &nv, steps, times, hs, record_at);
    Times tm;
    double x_end_native = 0.0;
    double x_end = 0.0, x_end_rec = 0.0, t_ctrl = 0.0, t_slide = 0.0, t_integ = 0.0, t_osc = 0.0, row[4];
    if (cg) { /* one pass of each, through the wrappers */
        macro_loop(&b, steps, 0, 1, row);
        check(get1(b.fmi, &b.plant, b.vr_plant_x, &x_end), &b.plant, "final x");
        int kinds[] = {K_STEP_SLIDE, K_STEP_INTEG, K_STEP_OSC, K_COPY};
        double *ts[] = {&t_slide, &t_integ, &t_osc, &t_ctrl};
        for (int k = 0; k < 4; ++k) one_kind(&b, kinds[k], steps, 1, ts[k]);
        start(&b, &b.plant);
        start(&b, &b.ctrl);
        w_macro_rec(&b, steps, row);
        check(get1(b.fmi, &b.plant, b.vr_plant_x, &x_end_rec), &b.plant, "final x");
        start(&b, &b.plant);
        start(&b, &b.ctrl);
        w_native_rec(&nv.plan, out);
        check(get1(b.fmi, &b.plant, b.vr_plant_x, &x_end_native), &b.plant, "final x");
        if (x_end_rec != x_end || x_end_native != x_end) die("the loops' final x differ", NULL);
        memset(&tm, 0, sizeof tm);
    } else {
        tm.macro = time_macro(&b, steps, repeat, 0, &x_end);
        tm.macro_rec = time_macro(&b, steps, repeat, 1, &x_end_rec);
        if (x_end_rec != x_end) die("recording changed the result", NULL);
        tm.native_rec = time_native(&b, steps, repeat, &nv.plan, out, &x_end_native);
        if (x_end_native != x_end) die("the native loop's final x differs from the floor's", NULL);
        tm.get_plant_x = time_kind(&b, K_GET_PLANT_X, steps, repeat, &t_ctrl);
        tm.set_ctrl_x = time_kind(&b, K_SET_CTRL_X, steps, repeat, &t_ctrl);
        tm.set_get_ctrl = time_kind(&b, K_SET_GET_CTRL, steps, repeat, &t_ctrl);
        tm.set_plant_u = time_kind(&b, K_SET_PLANT_U, steps, repeat, &t_ctrl);
        start(&b, &b.ctrl);
        start(&b, &b.plant);
        t_ctrl = 0.0;
        check(set1(b.fmi, &b.ctrl, b.vr_ctrl_x, 0.1), &b.ctrl, "set ctrl x");
        tm.step_ctrl = time_kind(&b, K_STEP_CTRL, steps, repeat, &t_ctrl);
        tm.step_slide = time_kind(&b, K_STEP_SLIDE, steps, repeat, &t_slide);
        tm.step_integ = time_kind(&b, K_STEP_INTEG, steps, repeat, &t_integ);
        tm.step_osc = time_kind(&b, K_STEP_OSC, steps, repeat, &t_osc);
        tm.copy = time_kind(&b, K_COPY, steps, repeat, &t_ctrl);
    }
    uint64_t bits;
    memcpy(&bits, &x_end, sizeof bits);
    const int ev_slide = get_int(b.fmi, &b.slide, b.vr_slide_events);
    const int ev_osc = get_int(b.fmi, &b.osc, b.vr_osc_events);
    printf("{\"fmi\": %d, \"steps\": %ld, \"repeat\": %d, \"mode\": \"%s\", \"x_end\": %.17g, "
           "\"x_end_bits\": \"%016llx\", \"slide_events\": %d, \"osc_events\": %d,\n \"ns\": {",
           b.fmi, steps, repeat, cg ? "cg" : "time", x_end, (unsigned long long)bits,
           ev_slide, ev_osc);
    printf("\"macro\": %.3f, \"macro_rec\": %.3f, \"native_rec\": %.3f, \"get_plant_x\": %.3f, \"set_ctrl_x\": %.3f, "
           "\"set_get_ctrl\": %.3f, \"set_plant_u\": %.3f, \"step_ctrl\": %.3f, \"step_slide\": %.3f, "
           "\"step_integ\": %.3f, \"step_osc\": %.3f, \"copy\": %.3f}}\n",
           tm.macro, tm.macro_rec, tm.native_rec, tm.get_plant_x, tm.set_ctrl_x, tm.set_get_ctrl, tm.set_plant_u, tm.step_ctrl,
           tm.step_slide, tm.step_integ, tm.step_osc, tm.copy);
    for (int k = 0; k < 5; ++k) {
        if (b.fmi == 2)
            fmus[k]->api.free2(fmus[k]->c);
        else
            fmus[k]->api.free3(fmus[k]->c);
        fmi_lib_close(fmus[k]->lib);
    }
    free(times);
    free(hs);
    free(record_at);
    free(out);
    return 0;
}
