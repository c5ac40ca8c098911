/* The two smallest pieces of fr_modal.h as inline functions, for the plants' per-step propagation (a call to
 * another file costs as much as the few multiplications they are): fr_modal_small and fr_modal_apply are these,
 * and the plants' sources include this header beside fr_modal.h. Internal: no header of the cores' API includes
 * it (the tests read those with cffi, which parses no function bodies). */
#ifndef FR_MODAL_INLINE_H
#define FR_MODAL_INLINE_H

#include "fr_modal.h"

/* Short times: |alpha t| <= 1 and kappa t^2 <= 1 (then the series applies, and rv is free of cancellation). */
static inline int fr_modal_small_inline(double alpha, double kappa, double t) {
    return alpha * t <= 1.0 && kappa * t * t <= 1.0;
}

/* Exact solution of one mode over f->t (Kim & Singh 2005, Eq. 7; Budai & Kovacs 2017, Eq. 1 for kappa = 0). */
static inline void fr_modal_apply_inline(const FrModalPhi *f, double v0, double a0, double f1, FrModalIncrement *r) {
    const double t = f->t, alpha = f->alpha;
    r->small = f->small;
    if (f->kappa == 0.0) {
        const double a = alpha * t;
        r->dy = t * (v0 + t * (f->s2 * a0 + t * f->s3 * f1));
        r->dv = t * (f->s1 * a0 + t * f->s2 * f1);
        r->rv = t * f->s2 * (t * f1 - a * a0); /* phi1 - 1 = z phi2: no cancellation */
        r->a = a0 + f1 * t - alpha * r->dv;
        return;
    }
    const double t2f1 = t * t * f1;
    r->dy = t * (f->p1_11 * v0 + f->p1_12 * a0) + t2f1 * f->p2_12;
    r->dv = t * (f->p1_21 * v0 + f->p1_22 * a0) + t2f1 * f->p2_22;
    r->rv = f->small ? t * (f->p1_21 * v0 + f->p1_22m1 * a0) + t2f1 * f->p2_22 : r->dv - t * a0;
    r->a = a0 + f1 * t - alpha * r->dv - f->kappa * r->dy;
}

#endif
