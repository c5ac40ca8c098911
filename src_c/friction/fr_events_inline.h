/* The dip rule of fr_first_event (fr_events.h) as an inline function, for callers that exclude an event on one
 * sub-interval without the search (FrictionMass's re-anchoring step). Internal: no header of the cores' API
 * includes it (the tests read those with cffi, which parses no function bodies). */
#ifndef FR_EVENTS_INLINE_H
#define FR_EVENTS_INLINE_H

#include <math.h>

/* Whether the sub-interval (p, q] with g(p) = gp >= 0 and g(q) >= 0 may hold a dip below zero that
 * fr_first_event searches for: an interior minimum (dg from - to +) whose larger end slope can take a
 * millionth of g(p) away over the sub-interval. */
static inline int fr_may_dip(double p, double gp, double dgp, double q, double dgq) {
    const double slope = fabs(dgp) > fabs(dgq) ? fabs(dgp) : fabs(dgq);
    return dgp < 0.0 && dgq > 0.0 && (q - p) * slope > 1e-6 * gp;
}

#endif
