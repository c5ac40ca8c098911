/* Event location on closed-form solutions: sampling fine enough that an oscillation cannot hide a double
 * crossing, interior minima found through the derivative, and Brent's method on the bracket. */
#ifndef FR_EVENTS_H
#define FR_EVENTS_H

#define FR_MAX_INDICATORS 2

/* Event indicators at time t: g[i] >= 0 while the current mode is valid, g[i] < 0 once event i has
 * happened; dg[i] = d g[i]/dt. ctx may cache what it evaluated. */
typedef void (*FrIndicatorFn)(void *ctx, double t, double *g, double *dg);

/* First instant in (ta, tb] at which one of the n <= FR_MAX_INDICATORS indicators falls below zero.
 * The interval is sampled at most dt_max apart; on each sub-interval a sign change is bracketed
 * directly, and a dip between two non-negative samples through the interior minimum (dg: - to +), unless
 * both end slopes are too small to take a millionth of g away over the sub-interval (round-off plateaus).
 * g_ta, dg_ta: the indicators at ta if already known (else NULL). If some g(ta) < 0 the event is at ta.
 * Returns 1 and sets *t_event (a point where g < 0, within 4 eps |t| + xtol of the crossing) and *which,
 * or returns 0 if there is no event. */
int fr_first_event(FrIndicatorFn fn, void *ctx, int n, double ta, double tb, double dt_max, double xtol,
                   const double *g_ta, const double *dg_ta, double *t_event, int *which);

#endif
