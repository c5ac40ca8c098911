/* A minimal FMI 2.0 / 3.0 co-simulation importer of our own (issue 14), portable C11: it loads an FMU's
 * binary with LoadLibrary (Windows, run here under wine) or dlopen (Linux x86_64 natively, Linux aarch64
 * under qemu), resolves the exported, unprefixed fmi2... / fmi3... functions and runs
 *
 *   LIB VER TOKEN conform FIXED_VR OUTPUT_VR OUT_VRS
 *       the conformance sequences: life cycle (instantiate, initialise, step, terminate, reset, again, free),
 *       illegal calls (doStep before initialisation, a fixed parameter after it, an output set, an unknown
 *       value reference, doStep after terminate, a wrong token, a bad step size) and FMU state (get / set,
 *       serialize / deserialize into a second instance, a corrupted blob refused). One line per check:
 *       "ok NAME" or "FAIL NAME: why".
 *   LIB VER TOKEN run H N SETS OUTS [U_VR DU_VR RATE]
 *       set parameters SETS ("vr=value,..." or "-") before initialisation, then N steps of H; OUTS are
 *       "r<vr>" (Real / Float64) or "i<vr>" (Integer / Int32) outputs, comma-separated. With U_VR DU_VR RATE
 *       the input u is the ramp RATE t: u = RATE t_k and du = RATE before each step. Prints "t y1 y2 ..."
 *       (%.17g, exact round trip) at the start and after every step.
 *   batch FILE
 *       every line of FILE is one of the above (fields separated by spaces); each job's output is framed by
 *       "== job N" and "== rc R" (one process per platform: wine and qemu start once).
 *
 * Exit status: 0 all checks passed, 1 a check failed, 2 bad usage or an FMI call failed.
 */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi_load.h"

#define MAX_VARS 64
#define MAX_ARGS 16

/* ---------------------------------------------------------------- one API over FMI 2 and FMI 3 */

typedef struct {
    int ver;
    void *lib;
    void *inst;
    char last_error[1024]; /* the last message logged with status Error */
    int n_errors;
    fmi2CallbackFunctions cb2;
    FmiApi fn;
} Fmu;

static void note_log(Fmu *f, int status, const char *msg) {
    if (status >= 3) {
        f->n_errors++;
        snprintf(f->last_error, sizeof f->last_error, "%s", msg);
    }
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)name;
    (void)category;
    char buf[1024];
    va_list ap;
    va_start(ap, message);
    vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    note_log((Fmu *)env, (int)status, buf);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)category;
    note_log((Fmu *)env, (int)status, message);
}

static void *alloc2(size_t n, size_t size) { return calloc(n, size); }

static int fmu_load(Fmu *f, const char *path, int ver) {
    memset(f, 0, sizeof *f);
    f->ver = ver;
    f->lib = fmi_lib_open(path);
    if (f->lib == NULL) {
        fprintf(stderr, "importer: cannot load %s\n", path);
        return -1;
    }
    return fmi_api_load(&f->fn, f->lib, ver, "importer", path);
}

/* a new instance in *inst; NULL when the FMU refuses */
static void *instantiate(Fmu *f, const char *name, const char *token) {
    if (f->ver == 2) {
        f->cb2.logger = logger2;
        f->cb2.allocateMemory = alloc2;
        f->cb2.freeMemory = free;
        f->cb2.stepFinished = NULL;
        f->cb2.componentEnvironment = f;
        return f->fn.instantiate2(name, fmi2CoSimulation, token, "", &f->cb2, fmi2False, fmi2False);
    }
    return f->fn.instantiate3(name, token, "", fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, f, logger3, NULL);
}

static void free_instance(Fmu *f, void *inst) {
    if (f->ver == 2) f->fn.free2(inst);
    else f->fn.free3(inst);
}

static int enter_init(Fmu *f, void *inst, double t0) {
    if (f->ver == 2) {
        int st = f->fn.setup2(inst, fmi2False, 0.0, t0, fmi2False, 0.0);
        return st != 0 ? st : (int)f->fn.enter2(inst);
    }
    return f->fn.enter3(inst, fmi3False, 0.0, t0, fmi3False, 0.0);
}

static int exit_init(Fmu *f, void *inst) { return f->ver == 2 ? f->fn.exit2(inst) : f->fn.exit3(inst); }
static int terminate(Fmu *f, void *inst) { return f->ver == 2 ? f->fn.terminate2(inst) : f->fn.terminate3(inst); }
static int reset(Fmu *f, void *inst) { return f->ver == 2 ? f->fn.reset2(inst) : f->fn.reset3(inst); }

static int set_real(Fmu *f, void *inst, unsigned vr, double v) {
    if (f->ver == 2) {
        fmi2ValueReference r = vr;
        return f->fn.set_real2(inst, &r, 1, &v);
    }
    fmi3ValueReference r = vr;
    return f->fn.set_real3(inst, &r, 1, &v, 1);
}

static int get_real(Fmu *f, void *inst, unsigned vr, double *v) {
    if (f->ver == 2) {
        fmi2ValueReference r = vr;
        return f->fn.get_real2(inst, &r, 1, v);
    }
    fmi3ValueReference r = vr;
    return f->fn.get_real3(inst, &r, 1, v, 1);
}

static int get_int(Fmu *f, void *inst, unsigned vr, double *v) {
    int st;
    if (f->ver == 2) {
        fmi2ValueReference r = vr;
        fmi2Integer i = 0;
        st = f->fn.get_int2(inst, &r, 1, &i);
        *v = (double)i;
    } else {
        fmi3ValueReference r = vr;
        fmi3Int32 i = 0;
        st = f->fn.get_int3(inst, &r, 1, &i, 1);
        *v = (double)i;
    }
    return st;
}

static int do_step(Fmu *f, void *inst, double t, double h) {
    if (f->ver == 2) return f->fn.do_step2(inst, t, h, fmi2True);
    fmi3Boolean event = fmi3False, terminate_ = fmi3False, early = fmi3False;
    fmi3Float64 last = 0.0;
    return f->fn.do_step3(inst, t, h, fmi3True, &event, &terminate_, &early, &last);
}

static int get_state(Fmu *f, void *inst, void **s) {
    return f->ver == 2 ? f->fn.get_state2(inst, s) : f->fn.get_state3(inst, s);
}
static int set_state(Fmu *f, void *inst, void *s) {
    return f->ver == 2 ? f->fn.set_state2(inst, s) : f->fn.set_state3(inst, s);
}
static int free_state(Fmu *f, void *inst, void **s) {
    return f->ver == 2 ? f->fn.free_state2(inst, s) : f->fn.free_state3(inst, s);
}
static int ser_size(Fmu *f, void *inst, void *s, size_t *n) {
    return f->ver == 2 ? f->fn.ser_size2(inst, s, n) : f->fn.ser_size3(inst, s, n);
}
static int serialize(Fmu *f, void *inst, void *s, unsigned char *buf, size_t n) {
    return f->ver == 2 ? f->fn.serialize2(inst, s, (fmi2Byte *)buf, n) : f->fn.serialize3(inst, s, buf, n);
}
static int deserialize(Fmu *f, void *inst, const unsigned char *buf, size_t n, void **s) {
    return f->ver == 2 ? f->fn.deserialize2(inst, (const fmi2Byte *)buf, n, s) : f->fn.deserialize3(inst, buf, n, s);
}

/* ---------------------------------------------------------------- conformance sequences */

typedef struct {
    int failed;
} Checks;

static void check(Checks *c, int cond, const char *name, const char *fmt, ...) {
    if (cond) {
        printf("ok %s\n", name);
        return;
    }
    char why[1200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    printf("FAIL %s: %s\n", name, why);
    c->failed = 1;
}

/* the call returned Error and the FMU logged a message containing `expect` */
static void check_refused(Checks *c, Fmu *f, int st, const char *name, const char *expect) {
    check(c, st == 3 && strstr(f->last_error, expect) != NULL, name, "status %d, last error \"%s\", expected \"%s\"",
          st, f->last_error, expect);
    f->last_error[0] = '\0';
}

static int parse_vrs(const char *s, unsigned vrs[], int max) {
    int n = 0;
    while (*s && n < max) {
        char *end;
        vrs[n++] = (unsigned)strtoul(s, &end, 10);
        s = (*end == ',') ? end + 1 : end;
        if (end == s && *s) return -1;
    }
    return n;
}

#define STEPS 40
#define H 1e-3

static int run_outputs(Fmu *f, void *inst, double t0, const unsigned vrs[], int n, double rows[][MAX_VARS]) {
    for (int k = 0; k < STEPS; ++k) {
        if (do_step(f, inst, t0 + k * H, H) != 0) return -1;
        for (int j = 0; j < n; ++j)
            if (get_real(f, inst, vrs[j], &rows[k][j]) != 0) return -1;
    }
    return 0;
}

static int conform(Fmu *f, const char *token, unsigned fixed_vr, unsigned output_vr, const char *outs) {
    Checks c = {0};
    unsigned vrs[MAX_VARS];
    int n = parse_vrs(outs, vrs, MAX_VARS);
    if (n <= 0) return 2;
    static double a[STEPS][MAX_VARS], b[STEPS][MAX_VARS], d[STEPS][MAX_VARS];

    /* life cycle */
    void *in = instantiate(f, "lifecycle", token);
    check(&c, in != NULL, "instantiate", "NULL instance (%s)", f->last_error);
    if (in == NULL) return 1;
    check_refused(&c, f, do_step(f, in, 0.0, H), "doStep_before_initialization", "not allowed in state Instantiated");
    check(&c, enter_init(f, in, 0.0) == 0 && exit_init(f, in) == 0, "initialize", "%s", f->last_error);
    double v = 0.0;
    get_real(f, in, fixed_vr, &v);
    check_refused(&c, f, set_real(f, in, fixed_vr, v), "fixed_parameter_after_initialization",
                  "fixed parameter may be set only before exitInitializationMode");
    check_refused(&c, f, set_real(f, in, output_vr, 0.0), "output_set", "only parameters and inputs can be set");
    check_refused(&c, f, get_real(f, in, 9999u, &v), "unknown_value_reference", "unknown value reference 9999");
    check_refused(&c, f, do_step(f, in, 0.0, 0.0), "zero_step", "step size > 0");
    check_refused(&c, f, do_step(f, in, 0.0, -H), "negative_step", "step size > 0");
    check(&c, do_step(f, in, 0.0, H) == 0, "doStep", "%s", f->last_error);
    check_refused(&c, f, do_step(f, in, 0.5, H), "doStep_wrong_time", "does not match the FMU's time");
    check(&c, terminate(f, in) == 0, "terminate", "%s", f->last_error);
    check_refused(&c, f, terminate(f, in), "terminate_twice", "terminate: not allowed in state Terminated");
    check_refused(&c, f, do_step(f, in, H, H), "doStep_after_terminate", "doStep: not allowed in state Terminated");
    check(&c, reset(f, in) == 0, "reset", "%s", f->last_error);
    check(&c, enter_init(f, in, 0.0) == 0 && exit_init(f, in) == 0 && do_step(f, in, 0.0, H) == 0,
          "usable_after_reset", "%s", f->last_error);
    check(&c, terminate(f, in) == 0, "terminate_after_reset", "%s", f->last_error);
    free_instance(f, in);

    void *bad = instantiate(f, "badtoken", "{00000000-0000-0000-0000-000000000000}");
    check(&c, bad == NULL, "wrong_token_refused", "instance created with a wrong token");
    if (bad != NULL) free_instance(f, bad);

    /* FMU state: get / set, serialize / deserialize into another instance */
    in = instantiate(f, "state", token);
    void *in2 = instantiate(f, "copy", token);
    if (in == NULL || in2 == NULL) return 2;
    int ok = enter_init(f, in, 0.0) == 0 && exit_init(f, in) == 0;
    for (int k = 0; ok && k < 50; ++k) ok = do_step(f, in, k * H, H) == 0;
    const double t1 = 50 * H;
    void *s = NULL;
    ok = ok && get_state(f, in, &s) == 0 && s != NULL;
    ok = ok && run_outputs(f, in, t1, vrs, n, a) == 0;
    ok = ok && set_state(f, in, s) == 0 && run_outputs(f, in, t1, vrs, n, b) == 0;
    check(&c, ok && memcmp(a, b, sizeof a) == 0, "state_get_set_repeats_the_run", "status or outputs differ (%s)",
          f->last_error);
    size_t size = 0;
    unsigned char *blob = NULL;
    void *s2 = NULL;
    ok = ser_size(f, in, s, &size) == 0 && size > 0 && (blob = (unsigned char *)malloc(size)) != NULL;
    ok = ok && serialize(f, in, s, blob, size) == 0;
    ok = ok && enter_init(f, in2, 0.0) == 0 && deserialize(f, in2, blob, size, &s2) == 0 && s2 != NULL;
    ok = ok && set_state(f, in2, s2) == 0 && run_outputs(f, in2, t1, vrs, n, d) == 0;
    check(&c, ok && memcmp(a, d, sizeof a) == 0, "serialized_state_repeats_the_run_in_another_instance",
          "status or outputs differ (%s)", f->last_error);
    if (blob != NULL) {
        unsigned char *zero = (unsigned char *)calloc(size, 1);
        void *s3 = NULL;
        if (zero != NULL) {
            check_refused(&c, f, deserialize(f, in2, zero, size, &s3), "corrupted_state_refused",
                          "not made by this FMU");
            free(zero);
        }
        blob[size / 2] ^= 0x5a;
        check_refused(&c, f, deserialize(f, in2, blob, size, &s3), "flipped_byte_refused", "");
    }
    free(blob);
    if (s2 != NULL) free_state(f, in2, &s2);
    if (s != NULL) free_state(f, in, &s);
    free_instance(f, in2);
    free_instance(f, in);
    return c.failed;
}

/* ---------------------------------------------------------------- a run with printed outputs */

static int print_row(Fmu *f, void *in, double t, const char *kinds, const unsigned vrs[], int n) {
    printf("%.17g", t);
    for (int j = 0; j < n; ++j) {
        double v = 0.0;
        int st = kinds[j] == 'i' ? get_int(f, in, vrs[j], &v) : get_real(f, in, vrs[j], &v);
        if (st != 0) return -1;
        printf(" %.17g", v);
    }
    printf("\n");
    return 0;
}

static int run(Fmu *f, const char *token, int argc, char **argv) {
    if (argc != 4 && argc != 7) return 2;
    const double h = strtod(argv[0], NULL);
    const long steps = strtol(argv[1], NULL, 10);
    char kinds[MAX_VARS];
    unsigned vrs[MAX_VARS];
    int n = 0;
    for (const char *p = argv[3]; *p && n < MAX_VARS;) {
        char *end;
        kinds[n] = *p++;
        vrs[n++] = (unsigned)strtoul(p, &end, 10);
        p = (*end == ',') ? end + 1 : end;
    }
    void *in = instantiate(f, "run", token);
    if (in == NULL) return 2;
    int st = enter_init(f, in, 0.0);
    if (strcmp(argv[2], "-") != 0) {
        for (const char *p = argv[2]; *p && st == 0;) {
            char *end;
            unsigned vr = (unsigned)strtoul(p, &end, 10);
            double v = strtod(end + 1, &end);
            st = set_real(f, in, vr, v);
            p = (*end == ',') ? end + 1 : end;
        }
    }
    const int ramp = argc == 7;
    const unsigned u_vr = ramp ? (unsigned)strtoul(argv[4], NULL, 10) : 0;
    const unsigned du_vr = ramp ? (unsigned)strtoul(argv[5], NULL, 10) : 0;
    const double rate = ramp ? strtod(argv[6], NULL) : 0.0;
    if (st == 0 && ramp) st = set_real(f, in, u_vr, 0.0) | set_real(f, in, du_vr, rate);
    if (st == 0) st = exit_init(f, in);
    if (st == 0) st = print_row(f, in, 0.0, kinds, vrs, n);
    for (long k = 0; k < steps && st == 0; ++k) {
        const double t = k * h; /* the FMU keeps time = n h exactly */
        if (ramp) st = set_real(f, in, u_vr, rate * t) | set_real(f, in, du_vr, rate);
        if (st == 0) st = do_step(f, in, t, h);
        if (st == 0) st = print_row(f, in, (k + 1) * h, kinds, vrs, n);
    }
    if (st != 0) fprintf(stderr, "importer: run failed with status %d: %s\n", st, f->last_error);
    terminate(f, in);
    free_instance(f, in);
    return st == 0 ? 0 : 2;
}

/* ---------------------------------------------------------------- jobs */

static int job(int argc, char **argv) {
    if (argc < 4) return 2;
    const int ver = atoi(argv[1]);
    if (ver != 2 && ver != 3) return 2;
    Fmu f;
    if (fmu_load(&f, argv[0], ver) != 0) return 2;
    int rc = 2;
    if (strcmp(argv[3], "conform") == 0 && argc == 7)
        rc = conform(&f, argv[2], (unsigned)strtoul(argv[4], NULL, 10), (unsigned)strtoul(argv[5], NULL, 10),
                     argv[6]);
    else if (strcmp(argv[3], "run") == 0)
        rc = run(&f, argv[2], argc - 4, argv + 4);
    fmi_lib_close(f.lib);
    return rc;
}

static int batch(const char *file) {
    FILE *fp = fopen(file, "r");
    if (fp == NULL) {
        fprintf(stderr, "importer: cannot open %s\n", file);
        return 2;
    }
    char line[4096];
    int worst = 0, k = 0;
    while (fgets(line, sizeof line, fp) != NULL) {
        char *args[MAX_ARGS];
        int n = 0;
        for (char *tok = strtok(line, " \t\r\n"); tok != NULL && n < MAX_ARGS; tok = strtok(NULL, " \t\r\n"))
            args[n++] = tok;
        if (n == 0) continue;
        printf("== job %d\n", k++);
        const int rc = job(n, args);
        printf("== rc %d\n", rc);
        fflush(stdout);
        if (rc > worst) worst = rc;
    }
    fclose(fp);
    return worst;
}

int main(int argc, char **argv) {
    if (argc == 3 && strcmp(argv[1], "batch") == 0) return batch(argv[2]);
    if (argc >= 5) return job(argc - 1, argv + 1);
    fprintf(stderr, "usage: fmi_importer LIB VER TOKEN conform|run ... | batch FILE\n");
    return 2;
}
