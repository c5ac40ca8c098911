/* Sampled P(D) law with quantisation and saturation (see sampled_p.h). */
#include "sampled_p.h"

#include <math.h>
#include <stdio.h>

int sampled_p_check(const SampledPParams *p, char *msg, size_t n) {
    struct {
        const char *name;
        double v;
        int ok;
        const char *range;
    } c[] = {
        {"kp", p->kp, isfinite(p->kp) && p->kp >= 0.0, ">= 0 (N/m)"},
        {"kd", p->kd, isfinite(p->kd) && p->kd >= 0.0, ">= 0 (N s/m)"},
        {"tau", p->tau, isfinite(p->tau) && p->tau > 0.0, "> 0 (s)"},
        {"x_ref", p->x_ref, isfinite(p->x_ref), "finite (m)"},
        {"u_max", p->u_max, isfinite(p->u_max) && p->u_max >= 0.0, ">= 0 (N), 0 = no saturation"},
        {"q", p->q, isfinite(p->q) && p->q >= 0.0, ">= 0 (m), 0 = no quantisation"},
        {"delay", (double)p->delay, p->delay == 0 || p->delay == 1, "0 or 1 (samples)"},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; ++i) {
        if (!c[i].ok) {
            snprintf(msg, n, "parameter %s = %g is out of range: must be %s", c[i].name, c[i].v, c[i].range);
            return 1;
        }
    }
    return 0;
}

double sampled_p_quantise(const SampledPParams *p, double x) { return p->q > 0.0 ? p->q * nearbyint(x / p->q) : x; }

double sampled_p_law(const SampledPParams *p, double x, double v) {
    double u = -p->kp * (sampled_p_quantise(p, x) - p->x_ref) - p->kd * v;
    if (p->u_max > 0.0) {
        if (u > p->u_max) u = p->u_max;
        if (u < -p->u_max) u = -p->u_max;
    }
    return u;
}
