/* Bracketing root finder for event location on closed-form solutions. */
#ifndef FR_ROOTS_H
#define FR_ROOTS_H

typedef double (*FrScalarFn)(const void *ctx, double x);

#define FR_BRENT_MAX_ITER 200

/* Brent-Dekker method (inverse quadratic interpolation and secant steps safeguarded by bisection) for the
 * boundary between f >= 0 and f < 0. On entry f(*x_ok) = f_ok >= 0 and f(*x_ev) = f_ev < 0 (either order
 * on the line); on return both are updated to a bracket of width <= 4 eps |x| + xtol, *x_ev on the side
 * where f < 0. Returns the number of evaluations of f. */
int fr_brent(FrScalarFn f, const void *ctx, double *x_ok, double f_ok, double *x_ev, double f_ev, double xtol);

#endif
