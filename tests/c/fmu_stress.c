/* Stress driver for the FMU binaries (issue 8): dlopen an FMU's shared library (FMI 2.0 or 3.0
 * co-simulation) and
 *
 *   cycles N     run N instantiate / initialise / step / save-restore state / terminate / free cycles in this
 *                process (every 4th leaves an FMU state for freeInstance to release); print the resident set
 *                size after a warm-up and at the end (kB)
 *   threads T N  T threads, each with its own two instances, N steps each, against the same jobs run
 *                serially first: every output of every step must agree bit for bit (3 threaded rounds)
 *   drift N      N steps of h: after step n the FMU's time (FMI 2 fmi2LastSuccessfulTime, FMI 3
 *                lastSuccessfulTime, and the independent variable vr 0) must be start + n h exactly, and
 *                every output finite
 *
 * usage: fmu_stress LIB.so VERSION TOKEN H START INPUT_VR AMP OUT_VRS PARAM MODE ARGS...
 *   OUT_VRS comma-separated value references of the Real outputs; INPUT_VR 0 = no input to drive;
 *   PARAM "vr:value" of a Real parameter set to value (1 + 0.002 j) in job j, or "0" for none.
 * The input is u_n = AMP s_j sin(2 pi n / P_j), a different amplitude s_j and period P_j per job j.
 * Exit status: 0 all checks passed, 1 a check failed, 2 bad usage or an FMI call failed.
 */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi_load.h"

#define MAX_OUTS 64
#define PI 3.14159265358979323846

typedef struct {
    int ver;
    const char *token;
    FmiApi fn;
} Api;

typedef struct {
    const Api *api;
    double h, start, amp;
    unsigned input_vr, param_vr;
    double param;
    unsigned outs[MAX_OUTS];
    size_t n_outs;
} Setup;

/* One instance and what it logged (errors counted, the first one kept). */
typedef struct {
    void *c;
    fmi2CallbackFunctions cb2;
    int errors;
    char first_error[512];
} Inst;

static void note_error(Inst *in, const char *cat, const char *msg) {
    if (in->errors++ == 0) snprintf(in->first_error, sizeof in->first_error, "[%s] %s", cat, msg);
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)name;
    if (status >= fmi2Error) note_error((Inst *)env, category, message);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    if (status >= fmi3Error) note_error((Inst *)env, category, message);
}

static void die(const Inst *in, const char *what) {
    fprintf(stderr, "fmu_stress: %s failed: %s\n", what, in && in->errors ? in->first_error : "(no message)");
    exit(2);
}

static void inst_new(const Setup *su, Inst *in, const char *name) {
    const Api *a = su->api;
    memset(in, 0, sizeof *in);
    if (a->ver == 2) {
        in->cb2.logger = logger2;
        in->cb2.allocateMemory = calloc;
        in->cb2.freeMemory = free;
        in->cb2.componentEnvironment = in;
        in->c = a->fn.instantiate2(name, fmi2CoSimulation, a->token, "file:///nonexistent", &in->cb2, fmi2False,
                                fmi2False);
    } else {
        in->c = a->fn.instantiate3(name, a->token, NULL, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, in,
                                logger3, NULL);
    }
    if (in->c == NULL) die(in, "instantiate");
}

static void inst_init(const Setup *su, Inst *in, int job) {
    const Api *a = su->api;
    int st = 0;
    if (su->param_vr != 0) {
        double p = su->param * (1.0 + 0.002 * job);
        st = a->ver == 2 ? (int)a->fn.set_real2(in->c, &su->param_vr, 1, &p)
                         : (int)a->fn.set_real3(in->c, &su->param_vr, 1, &p, 1);
        if (st > 1) die(in, "set parameter");
    }
    if (a->ver == 2) {
        st = a->fn.setup2(in->c, fmi2False, 0.0, su->start, fmi2False, 0.0);
        if (st == fmi2OK) st = a->fn.enter2(in->c);
        if (st == fmi2OK) st = a->fn.exit2(in->c);
    } else {
        st = a->fn.enter3(in->c, fmi3False, 0.0, su->start, fmi3False, 0.0);
        if (st == fmi3OK) st = a->fn.exit3(in->c);
    }
    if (st > 1) die(in, "initialisation");
}

static void inst_set_input(const Setup *su, Inst *in, double u) {
    if (su->input_vr == 0) return;
    const Api *a = su->api;
    int st = a->ver == 2 ? (int)a->fn.set_real2(in->c, &su->input_vr, 1, &u)
                         : (int)a->fn.set_real3(in->c, &su->input_vr, 1, &u, 1);
    if (st > 1) die(in, "set input");
}

/* One doStep from t; returns the FMU's lastSuccessfulTime. */
static double inst_step(const Setup *su, Inst *in, double t) {
    const Api *a = su->api;
    double last = NAN;
    int st;
    if (a->ver == 2) {
        st = a->fn.do_step2(in->c, t, su->h, fmi2True);
        if (st <= 1) st = a->fn.real_status2(in->c, fmi2LastSuccessfulTime, &last);
    } else {
        fmi3Boolean ev, term, early;
        st = a->fn.do_step3(in->c, t, su->h, fmi3True, &ev, &term, &early, &last);
    }
    if (st > 1) die(in, "doStep");
    return last;
}

static void inst_get(const Setup *su, Inst *in, const unsigned *vrs, size_t n, double *out) {
    const Api *a = su->api;
    int st = a->ver == 2 ? (int)a->fn.get_real2(in->c, vrs, n, out) : (int)a->fn.get_real3(in->c, vrs, n, out, n);
    if (st > 1) die(in, "get");
}

/* getFMUState, serialize, deserialize into a second state, restore that one, free both. */
static void inst_state_round_trip(const Setup *su, Inst *in) {
    const Api *a = su->api;
    void *s1 = NULL, *s2 = NULL;
    size_t size = 0;
    int st;
    if (a->ver == 2) {
        st = a->fn.get_state2(in->c, &s1);
        if (st == 0) st = a->fn.ser_size2(in->c, s1, &size);
    } else {
        st = a->fn.get_state3(in->c, &s1);
        if (st == 0) st = a->fn.ser_size3(in->c, s1, &size);
    }
    if (st != 0 || size == 0) die(in, "getFMUState / serializedFMUStateSize");
    unsigned char *buf = malloc(size);
    if (buf == NULL) die(NULL, "malloc");
    if (a->ver == 2) {
        st = a->fn.serialize2(in->c, s1, (fmi2Byte *)buf, size);
        if (st == 0) st = a->fn.deserialize2(in->c, (const fmi2Byte *)buf, size, &s2);
        if (st == 0) st = a->fn.set_state2(in->c, s2);
        if (st == 0) st = a->fn.free_state2(in->c, &s1);
        if (st == 0) st = a->fn.free_state2(in->c, &s2);
    } else {
        st = a->fn.serialize3(in->c, s1, buf, size);
        if (st == 0) st = a->fn.deserialize3(in->c, buf, size, &s2);
        if (st == 0) st = a->fn.set_state3(in->c, s2);
        if (st == 0) st = a->fn.free_state3(in->c, &s1);
        if (st == 0) st = a->fn.free_state3(in->c, &s2);
    }
    free(buf);
    if (st != 0) die(in, "serialize / deserialize / setFMUState / freeFMUState");
}

static void inst_terminate(const Setup *su, Inst *in) {
    int st = su->api->ver == 2 ? (int)su->api->fn.terminate2(in->c) : (int)su->api->fn.terminate3(in->c);
    if (st > 1) die(in, "terminate");
}

static void inst_reset(const Setup *su, Inst *in) {
    int st = su->api->ver == 2 ? (int)su->api->fn.reset2(in->c) : (int)su->api->fn.reset3(in->c);
    if (st > 1) die(in, "reset");
}

static void inst_free(const Setup *su, Inst *in) {
    if (su->api->ver == 2)
        su->api->fn.free2(in->c);
    else
        su->api->fn.free3(in->c);
    in->c = NULL;
}

static double input_of(const Setup *su, int job, uint64_t n) {
    double scale = 1.0 + 0.125 * job, period = 200.0 + 17.0 * job;
    return su->amp * scale * sin(2.0 * PI * (double)n / period);
}

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = (const unsigned char *)p;
    for (size_t i = 0; i < n; ++i) {
        h ^= b[i];
        h *= 1099511628211ull;
    }
    return h;
}

/* --- cycles --- */

static long rss_kb(void) {
    FILE *f = fopen("/proc/self/statm", "r");
    long size = 0, resident = 0;
    if (f == NULL) return -1;
    if (fscanf(f, "%ld %ld", &size, &resident) != 2) resident = -1;
    fclose(f);
    return resident < 0 ? -1 : resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static int run_cycles(const Setup *su, long n) {
    const long warm = n / 20 > 200 ? n / 20 : 200;
    long rss_warm = -1;
    double out[MAX_OUTS];
    for (long i = 0; i < n; ++i) {
        Inst in;
        inst_new(su, &in, "cycle");
        inst_init(su, &in, 0);
        if (i % 3 == 1) { /* reset in the middle and initialise again */
            inst_step(su, &in, su->start);
            inst_reset(su, &in);
            inst_init(su, &in, 0);
        }
        double t = su->start;
        for (int k = 0; k < 20; ++k) {
            inst_set_input(su, &in, input_of(su, (int)(i % 8), (uint64_t)k));
            t = inst_step(su, &in, t);
            if (k == 10) inst_state_round_trip(su, &in);
        }
        inst_get(su, &in, su->outs, su->n_outs, out);
        if (i % 4 == 3) { /* an FMU state left for freeInstance to release */
            void *kept = NULL;
            int st = su->api->ver == 2 ? (int)su->api->fn.get_state2(in.c, &kept) : (int)su->api->fn.get_state3(in.c, &kept);
            if (st != 0 || kept == NULL) die(&in, "getFMUState");
        }
        if (i % 2 == 0) inst_terminate(su, &in);
        inst_free(su, &in);
        if (i + 1 == warm) rss_warm = rss_kb();
    }
    long rss_end = rss_kb();
    printf("cycles %ld warmup %ld rss_warm_kb %ld rss_end_kb %ld growth_kb %ld\n", n, warm, rss_warm, rss_end,
           rss_end - rss_warm);
    return 0;
}

/* --- threads --- */

typedef struct {
    const Setup *su;
    int job;
    long n;
    pthread_barrier_t *barrier;
    uint64_t digest[2];
    double final[2][MAX_OUTS];
} Job;

/* Two instances of the FMU, stepped alternately with different inputs; a digest of every output. */
static void *run_job(void *arg) {
    Job *j = (Job *)arg;
    const Setup *su = j->su;
    Inst in[2];
    char name[32];
    double out[MAX_OUTS], t[2];
    for (int k = 0; k < 2; ++k) {
        snprintf(name, sizeof name, "job%d.%d", j->job, k);
        inst_new(su, &in[k], name);
        inst_init(su, &in[k], 2 * j->job + k);
        t[k] = su->start;
        j->digest[k] = 1469598103934665603ull;
    }
    if (j->barrier) pthread_barrier_wait(j->barrier);
    for (long n = 0; n < j->n; ++n) {
        for (int k = 0; k < 2; ++k) {
            inst_set_input(su, &in[k], input_of(su, 2 * j->job + k, (uint64_t)n));
            t[k] = inst_step(su, &in[k], t[k]);
            inst_get(su, &in[k], su->outs, su->n_outs, out);
            j->digest[k] = fnv(j->digest[k], out, su->n_outs * sizeof out[0]);
            j->digest[k] = fnv(j->digest[k], &t[k], sizeof t[k]);
            if (n == j->n / 2) inst_state_round_trip(su, &in[k]);
        }
    }
    for (int k = 0; k < 2; ++k) {
        inst_get(su, &in[k], su->outs, su->n_outs, j->final[k]);
        inst_terminate(su, &in[k]);
        inst_free(su, &in[k]);
    }
    return NULL;
}

static int run_threads(const Setup *su, int n_threads, long n) {
    Job *serial = calloc((size_t)n_threads, sizeof *serial), *par = calloc((size_t)n_threads, sizeof *par);
    pthread_t *tid = calloc((size_t)n_threads, sizeof *tid);
    if (serial == NULL || par == NULL || tid == NULL) die(NULL, "calloc");
    for (int i = 0; i < n_threads; ++i) {
        serial[i] = (Job){.su = su, .job = i, .n = n, .barrier = NULL};
        run_job(&serial[i]);
    }
    int bad = 0;
    for (int round = 0; round < 3; ++round) {
        pthread_barrier_t barrier;
        pthread_barrier_init(&barrier, NULL, (unsigned)n_threads);
        for (int i = 0; i < n_threads; ++i) {
            par[i] = (Job){.su = su, .job = i, .n = n, .barrier = &barrier};
            if (pthread_create(&tid[i], NULL, run_job, &par[i]) != 0) die(NULL, "pthread_create");
        }
        for (int i = 0; i < n_threads; ++i) pthread_join(tid[i], NULL);
        pthread_barrier_destroy(&barrier);
        for (int i = 0; i < n_threads; ++i) {
            for (int k = 0; k < 2; ++k) {
                int same = par[i].digest[k] == serial[i].digest[k] &&
                           memcmp(par[i].final[k], serial[i].final[k], su->n_outs * sizeof(double)) == 0;
                if (!same) bad = 1;
                if (round == 0 || !same)
                    printf("round %d job %d instance %d serial %016" PRIx64 " threaded %016" PRIx64 " %s\n", round,
                           i, k, serial[i].digest[k], par[i].digest[k], same ? "identical" : "DIFFERENT");
            }
        }
    }
    /* distinct jobs must give distinct results, or the comparison above proves nothing */
    int distinct = 1;
    for (int a = 0; a < 2 * n_threads; ++a)
        for (int b = a + 1; b < 2 * n_threads; ++b)
            if (serial[a / 2].digest[a % 2] == serial[b / 2].digest[b % 2]) distinct = 0;
    printf("threads %d steps %ld %s jobs_distinct %d\n", n_threads, n, bad ? "MISMATCH" : "all identical", distinct);
    free(serial);
    free(par);
    free(tid);
    return bad ? 1 : 0;
}

/* --- drift --- */

static int run_drift(const Setup *su, uint64_t n) {
    Inst in;
    unsigned vr0 = 0;
    double out[MAX_OUTS], t = su->start, naive = su->start, t0_var = 0.0;
    uint64_t mismatches = 0, nonfinite = 0;
    double max_err = 0.0;
    inst_new(su, &in, "drift");
    inst_init(su, &in, 0);
    for (uint64_t k = 1; k <= n; ++k) {
        inst_set_input(su, &in, input_of(su, 0, k));
        t = inst_step(su, &in, t);
        naive += su->h;
        double expected = su->start + (double)k * su->h;
        if (t != expected) {
            if (mismatches++ < 5)
                fprintf(stderr, "step %" PRIu64 ": time %.17g != start + n h = %.17g\n", k, t, expected);
            if (fabs(t - expected) > max_err || !isfinite(t)) max_err = fabs(t - expected);
        }
        inst_get(su, &in, su->outs, su->n_outs, out);
        for (size_t i = 0; i < su->n_outs; ++i)
            if (!isfinite(out[i]) && nonfinite++ < 5)
                fprintf(stderr, "step %" PRIu64 ": output vr %u = %g\n", k, su->outs[i], out[i]);
    }
    inst_get(su, &in, &vr0, 1, &t0_var);
    double expected = su->start + (double)n * su->h;
    if (t0_var != expected) ++mismatches;
    printf("drift steps %" PRIu64 " h %.17g final_time %.17g time_variable %.17g expected %.17g mismatches %" PRIu64
           " max_err %g nonfinite %" PRIu64 " naive_accumulation_err %g\n",
           n, su->h, t, t0_var, expected, mismatches, max_err, nonfinite, fabs(naive - expected));
    inst_terminate(su, &in);
    inst_free(su, &in);
    return mismatches || nonfinite ? 1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 11) {
        fprintf(stderr, "usage: %s LIB.so VERSION TOKEN H START INPUT_VR AMP OUT_VRS PARAM MODE ARGS...\n",
                argv[0]);
        return 2;
    }
    Api api;
    memset(&api, 0, sizeof api);
    api.ver = atoi(argv[2]);
    api.token = argv[3];
    void *lib = fmi_lib_open(argv[1]);
    if (lib == NULL) {
        fprintf(stderr, "fmu_stress: dlopen %s: %s\n", argv[1], fmi_lib_error());
        return 2;
    }
    if (fmi_api_load(&api.fn, lib, api.ver, "fmu_stress", argv[1]) != 0) return 2;
    Setup su;
    memset(&su, 0, sizeof su);
    su.api = &api;
    su.h = atof(argv[4]);
    su.start = atof(argv[5]);
    su.input_vr = (unsigned)strtoul(argv[6], NULL, 10);
    su.amp = atof(argv[7]);
    for (char *p = argv[8]; *p != '\0' && su.n_outs < MAX_OUTS;) {
        char *end;
        unsigned long vr = strtoul(p, &end, 10);
        if (end == p) break;
        su.outs[su.n_outs++] = (unsigned)vr;
        p = *end == ',' ? end + 1 : end;
    }
    char *colon = strchr(argv[9], ':');
    su.param_vr = (unsigned)strtoul(argv[9], NULL, 10);
    su.param = colon ? atof(colon + 1) : 0.0;
    const char *mode = argv[10];
    int rc;
    if (strcmp(mode, "cycles") == 0 && argc == 12) {
        rc = run_cycles(&su, atol(argv[11]));
    } else if (strcmp(mode, "threads") == 0 && argc == 13) {
        rc = run_threads(&su, atoi(argv[11]), atol(argv[12]));
    } else if (strcmp(mode, "drift") == 0 && argc == 12) {
        rc = run_drift(&su, (uint64_t)strtoull(argv[11], NULL, 10));
    } else {
        fprintf(stderr, "fmu_stress: unknown mode or wrong arguments: %s\n", mode);
        rc = 2;
    }
    fmi_lib_close(lib);
    return rc;
}
