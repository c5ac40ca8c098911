/* The sampled proportional(-derivative) law of Budai & Kovacs (2017), Eq. 1, with the digital effects of
 * real controllers: quantisation of the measured position, saturation, a computation delay. */
#ifndef SAMPLED_P_H
#define SAMPLED_P_H

#include <stddef.h>

typedef struct {
    double kp;       /* proportional gain [N/m] (N m/rad for rotation) */
    double kd;       /* derivative gain [N s/m], 0 = pure P as in the paper */
    double tau;      /* sampling period [s], > 0 */
    double x_ref;    /* reference position [m] */
    double u_max;    /* saturation |u| <= u_max [N]; 0 = no saturation */
    double q;        /* quantisation step of the measured position [m]; 0 = none */
    int delay;       /* computation delay in samples: 0 (paper) or 1 */
} SampledPParams;

/* 0 if valid, else writes a sentence naming the parameter, its value and the allowed range. */
int sampled_p_check(const SampledPParams *p, char *msg, size_t n);
/* Position as the converter sees it: q round(x / q) (x itself when q = 0) [m]. */
double sampled_p_quantise(const SampledPParams *p, double x);
/* Control force from one sample, Eq. 1: u = -kp (x_q - x_ref) - kd v, saturated to +-u_max [N]. */
double sampled_p_law(const SampledPParams *p, double x, double v);

#endif
