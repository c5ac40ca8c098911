/* Event location by sampling and bracketing (see fr_events.h). */
#include "fr_events.h"
#include "fr_events_inline.h"

#include <math.h>
#include <stddef.h>

#include "fr_roots.h"

typedef struct {
    FrIndicatorFn fn;
    void *ctx;
    int i;     /* which indicator */
    int deriv; /* 1: its derivative */
} Pick;

/* One indicator (or its rate) as a scalar function, for the root finder. */
static double pick(const void *vp, double t) {
    const Pick *pk = vp;
    double g[FR_MAX_INDICATORS], dg[FR_MAX_INDICATORS];
    pk->fn(pk->ctx, t, g, dg);
    return pk->deriv ? dg[pk->i] : g[pk->i];
}

/* First fall of one indicator below zero in (p, q], given g(p) >= 0. */
static int fall_in(const Pick *pk, double p, double gp, double dgp, double q, double gq, double dgq, double xtol,
                   double *t_root) {
    double ok = p, ev = q;
    if (gq < 0.0) {
        fr_brent(pick, pk, &ok, gp, &ev, gq, xtol);
        *t_root = ev;
        return 1;
    }
    /* a minimum inside (dg: - to +): does g dip below zero there? Not searched when both slopes are too
     * small to take even a millionth of g(p) away over the sub-interval (a plateau whose dg is round-off,
     * e.g. a terminal velocity or a settled spring), where a real dip would need dg to swing far from both
     * end values within 1/8 of a period. */
    if (fr_may_dip(p, gp, dgp, q, dgq)) {
        Pick d = *pk;
        d.deriv = 1;
        double lo = q, hi = p; /* dg >= 0 at lo, dg < 0 at hi */
        fr_brent(pick, &d, &lo, dgq, &hi, dgp, xtol);
        double tm = hi, gm = pick(pk, hi);
        const double g_lo = pick(pk, lo);
        if (g_lo < gm) {
            tm = lo;
            gm = g_lo;
        }
        if (gm < 0.0) {
            fr_brent(pick, pk, &ok, gp, &tm, gm, xtol);
            *t_root = tm;
            return 1;
        }
    }
    return 0;
}

/* First event in (ta, tb]: sample, bracket, refine. */
int fr_first_event(FrIndicatorFn fn, void *ctx, int n, double ta, double tb, double dt_max, double xtol,
                   const double *g_ta, const double *dg_ta, double *t_event, int *which) {
    double g[FR_MAX_INDICATORS], dg[FR_MAX_INDICATORS], gq[FR_MAX_INDICATORS], dgq[FR_MAX_INDICATORS];
    if (n < 1 || n > FR_MAX_INDICATORS || !(tb > ta)) return 0;
    if (g_ta != NULL && dg_ta != NULL)
        for (int i = 0; i < n; ++i) {
            g[i] = g_ta[i];
            dg[i] = dg_ta[i];
        }
    else
        fn(ctx, ta, g, dg);
    for (int i = 0; i < n; ++i)
        if (g[i] < 0.0) {
            *t_event = ta;
            *which = i;
            return 1;
        }
    double p = ta;
    while (p < tb) {
        double q = dt_max < tb - p ? p + dt_max : tb;
        if (!(q > p)) q = tb;
        fn(ctx, q, gq, dgq);
        int best = -1;
        double t_best = q;
        for (int i = 0; i < n; ++i) {
            const Pick pk = {fn, ctx, i, 0};
            double tr;
            if (fall_in(&pk, p, g[i], dg[i], q, gq[i], dgq[i], xtol, &tr) && (best < 0 || tr < t_best)) {
                best = i;
                t_best = tr;
            }
        }
        if (best >= 0) {
            *t_event = t_best;
            *which = best;
            return 1;
        }
        if (!(q < tb)) break;
        for (int i = 0; i < n; ++i) {
            g[i] = gq[i];
            dg[i] = dgq[i];
        }
        p = q;
    }
    return 0;
}
