/* Matrix exponential of a small dense matrix, exp(t A), by scaling and squaring with the [13/13] Pade
 * approximant (Higham 2005, "The scaling and squaring method for the matrix exponential revisited"): the
 * scaling s is the least with ||t A||_1 / 2^s <= theta_13 = 5.37, for which the approximant's backward error
 * is below the unit round-off. Used where a linear plant does not decouple into modes (fr_modal.h covers the
 * modes that do). No allocation; n <= FR_EXPM_MAX. */
#ifndef FR_EXPM_H
#define FR_EXPM_H

#define FR_EXPM_MAX 8

/* E = exp(t A) for the n x n row-major matrix A (1 <= n <= FR_EXPM_MAX, t A finite). Returns 0, or 1 if n
 * is out of range or t A is not finite (E untouched) or the Pade denominator is singular (cannot happen for
 * a finite t A after scaling; E untouched). */
int fr_expm(int n, const double *A, double t, double *E);

#endif
